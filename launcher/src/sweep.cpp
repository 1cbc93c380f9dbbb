#include "convoy/launcher/sweep.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "convoy/domain/exit_code.hpp"
#include "convoy/run/run_summary.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::launcher {
namespace {

namespace fs = std::filesystem;
using domain::ExitCode;
using run::JsonString;

// DIR/sweep.json: what report/sweep_report.py needs to build the table from the runs.
void WriteManifest(const fs::path& file, const SweepOptions& options,
                   const std::vector<SweepRun>& runs) {
  std::ofstream out(file);
  out << "{\n  \"scenario\": " << JsonString(fs::absolute(options.scenario_path).string())
      << ",\n  \"plant\": " << JsonString(run::ToString(options.plant)) << ",\n  \"fields\": [";
  for (std::size_t i = 0; i < options.axes.size(); ++i) {
    out << (i == 0 ? "" : ", ") << JsonString(options.axes[i].path);
  }
  out << "],\n  \"runs\": [\n";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    out << "    {\"name\": " << JsonString(runs[i].name) << ", \"set\": {";
    for (std::size_t j = 0; j < runs[i].overrides.size(); ++j) {
      out << (j == 0 ? "" : ", ") << JsonString(runs[i].overrides[j].path) << ": "
          << JsonString(runs[i].overrides[j].value);
    }
    out << "}}" << (i + 1 == runs.size() ? "\n" : ",\n");
  }
  out << "  ]\n}\n";
  out.close();
  if (!out) {
    throw std::runtime_error("cannot write " + file.string() + ": " + std::strerror(errno));
  }
}

// Starts one run with its output in `log`; the child's pid. Throws on fork failure.
pid_t Spawn(const std::vector<std::string>& args, const fs::path& log) {
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw std::runtime_error("cannot create " + log.string() + ": " + std::strerror(errno));
  }
  std::vector<char*> argv;
  for (const std::string& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    const int error = errno;
    close(fd);
    throw std::runtime_error(std::string("cannot fork a sim: ") + std::strerror(error));
  }
  if (pid == 0) {
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    const int null = open("/dev/null", O_RDONLY);
    if (null >= 0) dup2(null, STDIN_FILENO);
    execv(argv[0], argv.data());
    std::fprintf(stderr, "convoy sweep: cannot run %s: %s\n", argv[0], std::strerror(errno));
    _exit(127);
  }
  close(fd);
  return pid;
}

std::string DescribeStatus(int status) {
  if (WIFEXITED(status)) return "exit status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("signal ") + strsignal(WTERMSIG(status));
  return "status " + std::to_string(status);
}

std::string LastLines(const fs::path& file, int lines) {
  std::ifstream in(file);
  std::vector<std::string> all;
  for (std::string line; std::getline(in, line);) all.push_back(line);
  std::string tail;
  for (std::size_t i = all.size() > static_cast<std::size_t>(lines) ? all.size() - lines : 0;
       i < all.size(); ++i) {
    tail += "\n    " + all[i];
  }
  return tail;
}

}  // namespace

SweepAxis ParseSweepAxis(std::string_view text) {
  const std::size_t equals = text.find('=');
  if (equals == std::string_view::npos || equals == 0 || equals + 1 == text.size()) {
    throw std::invalid_argument(
        "--set: expected FIELD=V1,V2,... (e.g. robot_defaults.formation.d_m=0.3,0.4,0.5), got '" +
        std::string(text) + "'");
  }
  SweepAxis axis;
  axis.path = std::string(text.substr(0, equals));
  scenario::CheckFieldPath(axis.path);
  std::set<std::string> seen;
  std::string_view values = text.substr(equals + 1);
  while (true) {
    const std::size_t comma = values.find(',');
    std::string value(values.substr(0, comma));
    value.erase(0, value.find_first_not_of(" \t"));  // "0.3, 0.4" is "0.3,0.4"
    value.erase(value.find_last_not_of(" \t") + 1);
    if (value.empty()) {
      throw std::invalid_argument("--set " + axis.path + ": an empty value in '" +
                                  std::string(text.substr(equals + 1)) + "'");
    }
    if (!seen.insert(value).second) {
      throw std::invalid_argument("--set " + axis.path + ": the value " + value +
                                  " is listed twice");
    }
    axis.values.push_back(std::move(value));
    if (comma == std::string_view::npos) break;
    values = values.substr(comma + 1);
  }
  return axis;
}

std::vector<SweepRun> ExpandGrid(const std::vector<SweepAxis>& axes) {
  if (axes.empty()) throw std::invalid_argument("expected at least one --set FIELD=V1,V2,...");
  std::set<std::string> fields;
  std::size_t count = 1;
  for (const SweepAxis& axis : axes) {
    if (!fields.insert(axis.path).second) {
      throw std::invalid_argument("--set " + axis.path + " is given twice: list its values once");
    }
    if (axis.values.empty()) throw std::invalid_argument("--set " + axis.path + ": no values");
    if (count > kMaxSweepRuns / axis.values.size()) {
      throw std::invalid_argument("the grid has more than " + std::to_string(kMaxSweepRuns) +
                                  " runs: split the sweep");
    }
    count *= axis.values.size();
  }
  std::vector<SweepRun> runs;
  runs.reserve(count);
  std::vector<std::size_t> index(axes.size(), 0);
  for (std::size_t n = 0; n < count; ++n) {
    SweepRun run;
    char name[32];
    std::snprintf(name, sizeof name, "run-%04zu", n + 1);
    run.name = name;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      run.overrides.push_back({axes[a].path, axes[a].values[index[a]]});
    }
    runs.push_back(std::move(run));
    for (std::size_t a = axes.size(); a-- > 0;) {  // the last axis varies fastest
      if (++index[a] < axes[a].values.size()) break;
      index[a] = 0;
    }
  }
  return runs;
}

std::vector<std::string> SweepRunArgs(const std::string& convoy_path, const SweepOptions& options,
                                      const SweepRun& run) {
  std::vector<std::string> args{convoy_path, "sim", fs::absolute(options.scenario_path).string()};
  for (const scenario::FieldOverride& override : run.overrides) {
    args.insert(args.end(), {"--set", override.path + "=" + override.value});
  }
  args.insert(args.end(), {"--out", (fs::absolute(options.out_dir) / "runs" / run.name).string(),
                           "--plant", run::ToString(options.plant), "--quiet", "--no-csv"});
  if (!options.keep_records) args.emplace_back("--no-record");
  return args;
}

std::string ShellCommand(const std::vector<std::string>& args) {
  std::string command;
  for (const std::string& arg : args) {
    const bool plain = !arg.empty() && arg.find_first_not_of(
                                           "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                           "0123456789_-+=.,:/@%") == std::string::npos;
    if (!command.empty()) command += ' ';
    if (plain) {
      command += arg;
      continue;
    }
    command += '\'';
    for (const char c : arg) {
      if (c == '\'') {
        command += "'\\''";
      } else {
        command += c;
      }
    }
    command += '\'';
  }
  return command;
}

int RunSweep(const SweepOptions& options, const std::string& convoy_path,
             const std::atomic<bool>& interrupted) {
  std::vector<SweepRun> runs;
  try {
    runs = ExpandGrid(options.axes);
    // Every point is checked before anything runs: a value the loader refuses stops the sweep
    // here, not as one failed run among hundreds.
    for (const SweepRun& run : runs)
      scenario::LoadScenarioWith(options.scenario_path, run.overrides);
  } catch (const std::exception& error) {
    std::cerr << "convoy sweep: " << error.what() << "\n";
    return ExitCode::kBadInput;
  }
  const fs::path out_dir(options.out_dir);
  std::error_code ec;
  fs::create_directories(out_dir / "runs", ec);
  if (ec) {
    std::cerr << "convoy sweep: cannot create " << (out_dir / "runs").string() << ": "
              << ec.message() << "\n";
    return ExitCode::kBadInput;
  }
  try {
    WriteManifest(out_dir / "sweep.json", options, runs);
  } catch (const std::exception& error) {
    std::cerr << "convoy sweep: " << error.what() << "\n";
    return ExitCode::kBadInput;
  }

  if (!options.emit_jobs.empty()) {
    std::ofstream jobs(options.emit_jobs);
    for (const SweepRun& run : runs) {
      jobs << ShellCommand(SweepRunArgs(convoy_path, options, run)) << "\n";
    }
    jobs.close();
    if (!jobs) {
      std::cerr << "convoy sweep: cannot write " << options.emit_jobs << ": "
                << std::strerror(errno) << "\n";
      return ExitCode::kBadInput;
    }
    if (!options.quiet) {
      std::cerr << "convoy sweep: wrote " << runs.size() << " commands to " << options.emit_jobs
                << " (one run each; e.g. `parallel < " << options.emit_jobs
                << "`), then `convoy sweep --collect " << options.out_dir << "`\n";
    }
    return ExitCode::kOk;
  }

  const bool tty = isatty(STDERR_FILENO) != 0;
  std::map<pid_t, std::size_t> running;  // pid -> run index
  std::vector<std::string> failures;
  std::size_t next = 0, done = 0;
  const auto progress = [&] {
    if (options.quiet) return;
    std::fprintf(stderr, "%sconvoy sweep: %zu of %zu runs done, %zu running, %zu failed%s",
                 tty ? "\r" : "", done, runs.size(), running.size(), failures.size(),
                 tty ? "" : "\n");
  };
  int exit_code = ExitCode::kOk;
  while (done < runs.size()) {
    if (interrupted.load()) {
      for (const auto& [pid, index] : running) kill(pid, SIGTERM);
      exit_code = ExitCode::kInterrupted;
    }
    while (exit_code == ExitCode::kOk && next < runs.size() &&
           running.size() < static_cast<std::size_t>(options.jobs)) {
      const SweepRun& run = runs[next];
      const fs::path run_dir = out_dir / "runs" / run.name;
      fs::create_directories(run_dir, ec);
      try {
        if (ec) throw std::runtime_error("cannot create " + run_dir.string() + ": " + ec.message());
        running[Spawn(SweepRunArgs(convoy_path, options, run), run_dir / "sim.log")] = next;
      } catch (const std::exception& error) {
        std::cerr << "\nconvoy sweep: " << error.what() << "\n";
        exit_code = ExitCode::kRunFailed;
        break;
      }
      ++next;
    }
    if (running.empty()) break;
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      std::cerr << "\nconvoy sweep: waitpid: " << std::strerror(errno) << "\n";
      return ExitCode::kRunFailed;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const SweepRun& run = runs[it->second];
    running.erase(it);
    ++done;
    if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0) && exit_code != ExitCode::kInterrupted) {
      const fs::path log = out_dir / "runs" / run.name / "sim.log";
      failures.push_back(run.name + " (" + scenario::Describe(run.overrides) +
                         "): " + DescribeStatus(status) + "; " + log.string() + LastLines(log, 5));
    }
    progress();
  }
  if (tty && !options.quiet) std::fprintf(stderr, "\n");
  for (const std::string& failure : failures)
    std::cerr << "convoy sweep: failed " << failure << "\n";
  if (exit_code == ExitCode::kInterrupted) {
    std::cerr << "convoy sweep: interrupted: " << done << " of " << runs.size()
              << " runs ended (the running ones were stopped)\n";
    return exit_code;
  }
  if (exit_code == ExitCode::kOk && !failures.empty()) exit_code = ExitCode::kRunFailed;
  return exit_code;
}

}  // namespace convoy::launcher
