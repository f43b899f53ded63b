#pragma once
// Running the built `aerograd` binary as a subprocess from a test: a scratch
// area per test, the command's exit code and captured output, and a snapshot
// of every file in a folder to prove a refused command wrote nothing.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace ag::test {

inline const std::filesystem::path kAerogradBinary = AEROGRAD_BINARY_DIR "/apps/aerograd";

inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void write_file(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) lines.push_back(line);
  return lines;
}

struct CliResult {
  int exit_code = -1;
  std::string out, err;
};

// One scratch area per test (ctest runs tests in parallel):
//   inputs/   files the test hands to the tool
//   work/     the tool's working directory; every output path points here
//   capture/  the tool's stdout and stderr
class Scratch {
 public:
  explicit Scratch(const std::string& name)
      : root_(std::filesystem::current_path() / "cli_scratch" / name) {
    std::filesystem::remove_all(root_);
    std::filesystem::create_directories(inputs());
    std::filesystem::create_directories(work());
    std::filesystem::create_directories(root_ / "capture");
  }
  std::filesystem::path inputs() const { return root_ / "inputs"; }
  std::filesystem::path work() const { return root_ / "work"; }

  CliResult run(const std::vector<std::string>& args) const {
    const std::filesystem::path out = root_ / "capture" / "stdout", err = root_ / "capture" / "stderr";
    // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string&&.
    std::string cmd = "cd ";
    for (const std::string& piece :
         {shell_quote(work().string()), std::string(" && exec "), shell_quote(kAerogradBinary.string())})
      cmd += piece;
    for (const auto& a : args) {
      cmd += ' ';
      cmd += shell_quote(a);
    }
    for (const std::string& piece : {std::string(" >"), shell_quote(out.string()), std::string(" 2>"),
                                     shell_quote(err.string()), std::string(" </dev/null")})
      cmd += piece;
    const int status = std::system(cmd.c_str());
    CliResult r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read_file(out);
    r.err = read_file(err);
    return r;
  }

 private:
  std::filesystem::path root_;
};

// "Suite.Name" of the running test, with the '/' of parameterised names
// replaced so that it can name a folder.
inline std::string current_test_name() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "." + info->name();
  for (char& c : name)
    if (c == '/') c = '_';
  return name;
}

// Every entry under `root`, by path relative to it: a file maps to its bytes,
// a folder to "<dir>" (so that an empty folder created by the tool shows too),
// anything else (a FIFO) to "<not a regular file>".
using TreeSnapshot = std::map<std::string, std::string>;

inline TreeSnapshot snapshot_tree(const std::filesystem::path& root) {
  TreeSnapshot snap;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    const std::string rel = std::filesystem::relative(e.path(), root).string();
    // A FIFO is not read: that would wait for a writer.
    snap[rel] = e.is_directory()       ? std::string("<dir>")
                : e.is_regular_file() ? read_file(e.path())
                                      : std::string("<not a regular file>");
  }
  return snap;
}

// The differences between two snapshots, one line each; empty when equal.
inline std::string tree_changes(const TreeSnapshot& before, const TreeSnapshot& after) {
  std::string changes;
  for (const auto& [path, bytes] : before) {
    const auto it = after.find(path);
    if (it == after.end()) changes += "removed: " + path + "\n";
    else if (it->second != bytes) changes += "changed: " + path + "\n";
  }
  for (const auto& [path, bytes] : after)
    if (!before.count(path)) changes += "added: " + path + "\n";
  return changes;
}

}  // namespace ag::test
