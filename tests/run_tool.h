// Runs the osdg2 command-line tool (OSDG2_BINARY), or any shell command, for
// the CLI tests.
#pragma once

#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace osdg2::test {

struct ToolRun {
    int exitCode;        // -1 when killed by a signal
    std::string output;  // stdout and stderr together
};

// A shell command line, stdout and stderr together.
inline ToolRun runCommand(const std::string& commandLine) {
    const std::string command = commandLine + " 2>&1";
    FILE* pipe = popen(command.c_str(), "r");
    if (!pipe) return {-1, ""};
    std::string output;
    char buffer[4096];
    std::size_t count;
    while ((count = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, count);
    const int status = pclose(pipe);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

inline ToolRun runTool(const std::string& arguments) { return runCommand(std::string(OSDG2_BINARY) + " " + arguments); }

}  // namespace osdg2::test
