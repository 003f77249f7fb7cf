# the counting allocator replaces malloc and operator new for the whole binary: keep it alone
qwr_test(alloc_tests SOURCES step_allocation_test.cc sac_allocation_test.cc
         ALONE counting_allocator.cc LIBS qwr_algorithms)
