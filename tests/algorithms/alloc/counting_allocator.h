// A counting allocator for this test binary: malloc, calloc, realloc, the aligned variants and
// every global operator new are replaced (glibc's __libc_* do the work), and each call made
// while counting is on increments a counter. Eigen allocates through malloc and the standard
// library through operator new, so both are seen.
#ifndef QWR_TESTS_ALGORITHMS_ALLOC_COUNTING_ALLOCATOR_H_
#define QWR_TESTS_ALGORITHMS_ALLOC_COUNTING_ALLOCATOR_H_

#include <cstdint>

namespace qwr::testing {

// Starts counting from zero.
void StartCountingAllocations();
// Stops counting and returns the number of allocations since StartCountingAllocations().
int64_t StopCountingAllocations();

// Counts the allocations made by `fn`.
template <typename Fn>
int64_t CountAllocations(Fn&& fn) {
  StartCountingAllocations();
  fn();
  return StopCountingAllocations();
}

}  // namespace qwr::testing

#endif  // QWR_TESTS_ALGORITHMS_ALLOC_COUNTING_ALLOCATOR_H_
