#include "allocation_counter.hpp"

#include <atomic>
#include <cstddef>

// glibc's allocator entry points; defining malloc/calloc/realloc in the test executable
// interposes them for every library it loads (libstdc++'s operator new calls malloc).
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* __libc_calloc(std::size_t count, std::size_t size);
extern "C" void* __libc_realloc(void* pointer, std::size_t size);

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};

inline void note() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" void* malloc(std::size_t size) {
  note();
  return __libc_malloc(size);
}

extern "C" void* calloc(std::size_t count, std::size_t size) {
  note();
  return __libc_calloc(count, size);
}

extern "C" void* realloc(void* pointer, std::size_t size) {
  note();
  return __libc_realloc(pointer, size);
}

namespace dlomimic::testing {

CountAllocations::CountAllocations() {
  g_allocations.store(0);
  g_counting.store(true);
}

CountAllocations::~CountAllocations() { g_counting.store(false); }

long CountAllocations::count() const { return g_allocations.load(); }

}  // namespace dlomimic::testing
