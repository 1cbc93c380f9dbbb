#include "convoy/launcher/launch.hpp"

#include <exception>
#include <iostream>
#include <stdexcept>
#include <string>

#include "convoy/domain/dds_address.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/scenario/scenario.hpp"
#include "launch_run.hpp"

namespace convoy::launcher {

void LaunchOptions::Validate() const {
  if (mode && *mode != "lockstep" && *mode != "realtime") {
    throw std::invalid_argument("--mode: expected lockstep or realtime, got " + *mode);
  }
  if (discovery != "auto" && discovery != "simple" && discovery != "server") {
    throw std::invalid_argument("--discovery: expected auto, simple or server, got " + discovery);
  }
  if (domain_id && (*domain_id < 0 || *domain_id > domain::kMaxDdsDomainId)) {
    throw std::invalid_argument("--domain: expected 0.." + std::to_string(domain::kMaxDdsDomainId) +
                                ", got " + std::to_string(*domain_id));
  }
}

int RunLaunch(const LaunchOptions& options) {
  scenario::Scenario scenario;
  try {
    scenario = scenario::LoadScenario(options.scenario_path);
    options.Validate();
  } catch (const std::exception& error) {
    std::cerr << "convoy launch: " << error.what() << "\n";
    return domain::ExitCode::kBadInput;
  }
  LaunchRun launch(options, std::move(scenario));
  return launch.Run();
}

}  // namespace convoy::launcher
