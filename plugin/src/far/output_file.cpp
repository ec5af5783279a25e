// Atomic output files: a temporary in the same folder (so that the rename
// does not cross file systems), fsync before the rename (so that a crash
// right after it cannot leave an empty file under the new name).
#include "osdg2/far/output_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace osdg2::far {

namespace {

std::string because(int error) { return error != 0 ? std::string(" (") + std::strerror(error) + ")" : ""; }

// 0, or the errno of the failing open or fsync.
int syncToDisk(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return errno;
    const int error = ::fsync(fd) == 0 ? 0 : errno;
    ::close(fd);
    return error;
}

}  // namespace

void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
    static std::atomic<unsigned> serial{0};  // distinct temporaries for the threads of one process
    const std::string temporary = path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(serial++);
    auto fail = [&](const std::string& what, int error) {
        std::remove(temporary.c_str());
        throw std::runtime_error(path + ": " + what + because(error));
    };
    {
        errno = 0;
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        if (!out) fail("cannot create output file", errno);
        try {
            write(out);
        } catch (...) {
            out.close();
            std::remove(temporary.c_str());
            throw;
        }
        errno = 0;
        out.flush();
        if (!out) fail("write failed", errno);
        out.close();
        if (!out) fail("write failed", errno);
    }
    if (const int error = syncToDisk(temporary)) fail("write failed", error);
    if (std::rename(temporary.c_str(), path.c_str()) != 0) fail("cannot rename the temporary output into place", errno);
}

}  // namespace osdg2::far
