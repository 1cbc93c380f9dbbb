#pragma once
// Where DDS traffic goes, as the scenario file, the command lines and the DDS edge all check
// it: the range of DDS domain ids and a discovery server's "host:port".
#include <optional>
#include <string>
#include <string_view>

namespace convoy::domain {

// The largest DDS domain id. Fast DDS (the RTPS well-known port mapping) puts domain d on UDP
// ports from 7400 + 250 d: domain 232 starts at 65400, the last start below 65536.
inline constexpr int kMaxDdsDomainId = 232;

struct HostPort {
  std::string host;  // a name or an address, as given
  int port = 0;      // 1..65535
};

// "host:port" split at its last colon (so "::1:11811" is host "::1"), with a non-empty host and
// a decimal port in 1..65535; nullopt for anything else.
inline std::optional<HostPort> ParseHostPort(std::string_view text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string_view::npos || colon == 0) return std::nullopt;
  const std::string_view digits = text.substr(colon + 1);
  if (digits.empty() || digits.size() > 5 ||
      digits.find_first_not_of("0123456789") != std::string_view::npos) {
    return std::nullopt;
  }
  int port = 0;
  for (const char digit : digits) port = port * 10 + (digit - '0');
  if (port < 1 || port > 65535) return std::nullopt;
  return HostPort{std::string(text.substr(0, colon)), port};
}

}  // namespace convoy::domain
