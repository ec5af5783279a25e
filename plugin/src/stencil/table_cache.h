// The per-valence caches of the stencil layer (private).
#pragma once

#include "osdg2/stencil/cap_stencil.h"

#include <map>
#include <memory>
#include <mutex>
#include <utility>

namespace osdg2::stencil::detail {

// One cache per table type: computed on first use, shared afterwards, safe
// from several threads. The value is computed outside the map lock so that
// other keys proceed meanwhile; an exception leaves the flag unset and the
// next caller retries.
template <class Table, class Compute>
std::shared_ptr<const Table> cached(int valence, Variant variant, Compute&& compute) {
    struct Entry {
        std::once_flag once;
        std::shared_ptr<const Table> table;
    };
    static std::mutex mutex;
    static std::map<std::pair<int, Variant>, std::shared_ptr<Entry>> cache;
    std::shared_ptr<Entry> entry;
    {
        std::lock_guard<std::mutex> lock(mutex);
        auto& slot = cache[{valence, variant}];
        if (!slot) slot = std::make_shared<Entry>();
        entry = slot;
    }
    std::call_once(entry->once, [&] { entry->table = std::make_shared<const Table>(compute()); });
    return entry->table;
}

}  // namespace osdg2::stencil::detail
