// Output files that are whole or absent: written to a temporary file in the
// same folder, flushed to disk and renamed over the destination, so that a
// failure (no space, no permission, a crash) never leaves a half-written one.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace osdg2::far {

// Calls `write` with a stream on "<path>.tmp.<pid>.<n>", then syncs and renames
// it to `path`; on any failure (the stream's or `write`'s exception) removes
// the temporary and throws std::runtime_error "<path>: <what failed> (<errno
// text>)", or rethrows `write`'s exception. Killed half-way, the process
// leaves at most the temporary, never a partial `path`.
// Thread safety: reentrant; concurrent writers of one path each write their
// own temporary and the last rename wins.
void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

}  // namespace osdg2::far
