#pragma once
// Counts heap allocations (malloc/calloc/realloc, hence also operator new and Eigen's dynamic
// matrices) made by this thread's code while a CountAllocations is alive, so that the tests can
// check the "the per-cycle path never allocates" rule of STYLE.md instead of trusting it.
// The interposed allocator lives in allocation_counter.cpp (glibc: forwards to __libc_malloc).
namespace dlomimic::testing {

//! Number of allocations since construction; counting stops at destruction. Not nestable.
class CountAllocations {
 public:
  CountAllocations();
  ~CountAllocations();
  CountAllocations(const CountAllocations&) = delete;
  CountAllocations& operator=(const CountAllocations&) = delete;
  long count() const;
};

}  // namespace dlomimic::testing
