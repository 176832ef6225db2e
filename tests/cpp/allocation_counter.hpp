// The counters of test_allocation.cpp's replaced operator new and (on glibc) malloc, for the
// other tests of the allocation executable.
#pragma once

namespace agonist::testing {

/// Every operator new and (where counted) malloc, calloc and realloc call so far.
long heap_allocations() noexcept;

}  // namespace agonist::testing
