// The tests' one process runner: the osdg2 command-line tool (OSDG2_BINARY)
// or any shell command, and what the CLI tests check of a failure (one line,
// the exit code, no file left behind).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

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

inline int lineCount(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

// One line, ending in a newline, exit `code`, containing `contains`.
inline void expectOneLineError(const ToolRun& run, int code, const std::string& contains) {
    EXPECT_EQ(run.exitCode, code) << run.output;
    EXPECT_EQ(lineCount(run.output), 1) << run.output;
    EXPECT_NE(run.output.find(contains), std::string::npos) << "expected '" << contains << "' in: " << run.output;
}

// `text` in a file of the test's temporary folder; returns its path.
inline std::string writeTempFile(const std::string& name, const std::string& text) {
    const std::string path = ::testing::TempDir() + name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

// === Writers that fail

enum class FailingFolder {
    ReadOnly,  // a read-only tmpfs: the output cannot be created
    Full,      // an 8 KiB tmpfs: writing runs out of space (ENOSPC) half-way
    Occupied,  // the output's name is taken by a non-empty folder: the rename fails
};

struct FailedWrite {
    std::string skipped;  // why the folder could not be made; empty when the command ran
    ToolRun run;
    std::string output;                 // the path the command was to write
    std::vector<std::string> leftover;  // what the folder holds afterwards
};

// Runs `command`, in which "{out}" stands for `fileName` in a folder that
// fails as `kind` says. ReadOnly and Full mount a tmpfs over a fresh folder
// in a private mount namespace (unshare -m: root only; nothing outside the
// command sees it).
inline FailedWrite runWithFailingFolder(FailingFolder kind, const std::string& command, const std::string& fileName) {
    static int serial = 0;
    const std::string folder = ::testing::TempDir() + "failing_" + std::to_string(::getpid()) + "_" + std::to_string(++serial);
    std::filesystem::remove_all(folder);
    std::filesystem::create_directories(folder);
    FailedWrite result;
    result.output = folder + "/" + fileName;
    std::string line = command;
    for (std::size_t at; (at = line.find("{out}")) != std::string::npos;) line.replace(at, 5, result.output);
    const std::string listing = folder + ".listing";
    if (kind == FailingFolder::Occupied) {
        std::filesystem::create_directories(result.output);
        std::ofstream(result.output + "/kept") << "kept\n";
        result.run = runCommand(line);
        for (const auto& entry : std::filesystem::directory_iterator(folder)) result.leftover.push_back(entry.path().filename());
        if (!std::filesystem::exists(result.output + "/kept")) result.leftover.push_back(fileName + "/kept is gone");
        return result;
    }
    if (::geteuid() != 0 || runCommand("command -v unshare").exitCode != 0) {
        result.skipped = "needs root and unshare(1) for a private tmpfs";
        return result;
    }
    const std::string options = kind == FailingFolder::ReadOnly ? "ro,size=64k" : "size=8k";
    const std::string script = folder + ".sh";
    std::ofstream(script) << "mount -t tmpfs -o " << options << " osdg2-test '" << folder << "' || exit 97\n"
                          << line << "\ncode=$?\nls -A '" << folder << "' > '" << listing << "'\nexit $code\n";
    result.run = runCommand("unshare -m sh '" + script + "'");
    if (result.run.exitCode == 97) {
        result.skipped = "mount -t tmpfs failed: " + result.run.output;
        return result;
    }
    std::ifstream in(listing);
    for (std::string name; std::getline(in, name);) result.leftover.push_back(name);
    return result;
}

// The failure every writer owes: exit 1, one line naming the output, and no
// file (nor temporary) left in the folder but what was there.
inline void expectCleanFailure(const FailedWrite& write, FailingFolder kind, const std::string& what) {
    if (!write.skipped.empty()) {
        const char* ci = std::getenv("CI");
        if (ci && std::string(ci) == "true") ADD_FAILURE() << what << ": " << write.skipped << " (CI=true)";
        std::printf("[ skipped  ] %s: %s\n", what.c_str(), write.skipped.c_str());
        return;
    }
    SCOPED_TRACE(what);
    expectOneLineError(write.run, 1, write.output);
    const std::vector<std::string> expected =
        kind == FailingFolder::Occupied ? std::vector<std::string>{std::filesystem::path(write.output).filename()}
                                        : std::vector<std::string>{};
    EXPECT_EQ(write.leftover, expected);
}

}  // namespace osdg2::test
