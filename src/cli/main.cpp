// The `landsight` command: subcommands for each stage of the flow pipeline, the whole pipeline
// over a sequence, the built-in sample flight, and the backends this build has.
//
// Error contract: every failure is one line "landsight: error: <message>" on stderr; exit code 1
// for errors while running, 2 for command-line usage errors; nothing is left half-written.
#include <exception>
#include <iostream>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>

#include "cli/cli_common.h"
#include "landsight/backend.h"
#include "landsight/config.h"
#include "landsight/error.h"

namespace {

// One line, whatever the message: OpenCV's and some OS messages contain newlines.
std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

int fail(const std::string& message, int code) {
  std::cerr << "landsight: error: " << one_line(message) << std::endl;
  return code;
}

// `landsight --version`: what this binary is and was built with, so that a bug report or a
// benchmark table can say exactly which build produced it. The git revision and the flags are
// those of the last CMake configure.
std::string version_text() {
  std::ostringstream out;
  out << "landsight " << LANDSIGHT_VERSION << " (git " << LANDSIGHT_GIT_REVISION << ")\n"
      << "build: " << LANDSIGHT_BUILD_FLAGS << "\n"  // compiler, version, build type, flags
      << "target: " << LANDSIGHT_TARGET_PROCESSOR << "\n"
      << "default backend: " << LANDSIGHT_DEFAULT_BACKEND << "\n"
      << "backends compiled in:";
  for (landsight::Backend b : landsight::kAllBackends) {
    const landsight::BackendStatus s = landsight::backend_status(b);
    if (!s.compiled) continue;
    out << "\n  " << landsight::backend_name(b) << ": "
        << (s.available ? "available" : "unavailable") << " (" << s.detail << ")";
  }
  return out.str();
}

}  // namespace

int main(int argc, char** argv) {
  namespace cli = landsight::cli;
  try {
    // OpenCV's own log lines would break the one-line error contract; failures reach us as
    // empty results or exceptions anyway.
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    CLI::App app{
        "landsight: optical-flow surface roughness for drone landing (FAST corners, pyramidal "
        "Lucas-Kanade, RANSAC flow-field fit) and the self-supervised appearance model learned "
        "from it (textons, regression, Naive Bayes, segmentation, landing).\nRun 'landsight COMMAND --help' for a command's "
        "options.",
        "landsight"};
    app.set_version_flag("--version", version_text,
                         "Print the version, git revision, compiler, flags and backends, then exit");
    app.require_subcommand(1, 1);
    app.fallthrough(false);
    cli::Action action;
    cli::add_backends_command(app, action);
    cli::add_corners_command(app, action);
    cli::add_track_command(app, action);
    cli::add_flow_command(app, action);
    cli::add_sample_command(app, action);
    cli::add_train_command(app, action);
    cli::add_predict_command(app, action);
    cli::add_segment_command(app, action);
    cli::add_run_command(app, action);
    cli::add_model_command(app, action);
    cli::add_synth_command(app, action);
    cli::add_eval_command(app, action);
    cli::add_demo_command(app, action);
    // CLI11 reports an unknown command as "A subcommand is required"; name it instead.
    if (argc > 1 && argv[1][0] != '-') {
      bool known = false;
      std::string names;
      for (const CLI::App* sub : app.get_subcommands({})) {
        known |= sub->get_name() == argv[1];
        names += (names.empty() ? "" : ", ") + sub->get_name();
      }
      if (!known) return fail(std::string("unknown command '") + argv[1] + "' (commands: " + names + ")", 2);
    }
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
      return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
      return app.exit(e);
    } catch (const CLI::ParseError& e) {
      if (e.get_exit_code() == 0) return app.exit(e);
      const auto given = app.get_subcommands();
      const std::string help = given.empty() ? "landsight --help" : "landsight " + given.front()->get_name() + " --help";
      return fail(std::string(e.what()) + " (run '" + help + "')", 2);
    }
    if (!action) return fail("no command given (run 'landsight --help')", 2);
    return action();
  } catch (const landsight::Error& e) {
    return fail(e.what(), 1);
  } catch (const cv::Exception& e) {
    return fail("OpenCV: " + e.msg, 1);
  } catch (const std::bad_alloc&) {
    return fail("out of memory", 1);
  } catch (const std::exception& e) {
    return fail(e.what(), 1);
  }
}
