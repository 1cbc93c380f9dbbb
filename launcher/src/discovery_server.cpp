#include "convoy/launcher/discovery_server.hpp"

namespace convoy::launcher {

std::vector<std::string> DiscoveryServerCommandLine::ToArgs() const {
  return {"-i", std::to_string(server_id), "-l", listen_address, "-p", std::to_string(port)};
}

}  // namespace convoy::launcher
