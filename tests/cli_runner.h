// Runs the built `landsight` command (LANDSIGHT_CLI, set by tests/CMakeLists.txt) from the CLI
// tests, with stdout and stderr captured.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "test_support.h"

namespace landsight::test {

// Single-quotes `s` for /bin/sh.
inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

struct CliResult {
  int code = -1;
  std::string out;
  std::string err;
};

// Runs the CLI with `args`, stdout and stderr captured in files of `dir`. `env` is prepended
// (e.g. "LANDSIGHT_BACKEND=foo"); LANDSIGHT_BACKEND from the caller's environment is kept
// otherwise, so CI can run these tests per backend.
inline CliResult run_cli(const std::vector<std::string>& args, const TempDir& dir,
                         const std::string& env = "", const std::filesystem::path& cwd = {}) {
  // In `cwd` when given: outputs named by a relative path (a report that records its own
  // command line) can then be compared between runs in different folders.
  std::string cmd = cwd.empty() ? "" : "cd " + shell_quote(cwd.string()) + " && ";
  if (!env.empty()) cmd.append(env).append(1, ' ');
#ifdef LANDSIGHT_CLI_RUNNER
  // A cross build's tests run under an emulator, and so must the command they start.
  cmd.append(LANDSIGHT_CLI_RUNNER).append(1, ' ');
#endif
  cmd += shell_quote(LANDSIGHT_CLI);
  // append() rather than "literal" + std::string: GCC 12 warns falsely (-Wrestrict) on that.
  for (const auto& a : args) cmd.append(1, ' ').append(shell_quote(a));
  const std::string out = dir / ".stdout", err = dir / ".stderr";
  cmd.append(" >").append(shell_quote(out)).append(" 2>").append(shell_quote(err));
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

}  // namespace landsight::test
