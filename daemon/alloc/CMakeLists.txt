# Heap-allocation counting: a leaf that depends on nothing of the project (the control, sim and
# driver tests use it too, which is why the top-level CMakeLists.txt adds it before them).
#  - spray_alloc: the counters (HeapAllocationCounter), a static library;
#  - spray_alloc_counter: the hooks (replacement operator new/delete, glibc malloc interposition),
#    an OBJECT library: link it into EXECUTABLES only (spray-rigd, tests, benchmarks) - see the
#    comment at the top of alloc_counter_hooks.cpp for why. It brings spray_alloc with it.
add_library(spray_alloc STATIC heap_allocation_counter.cpp)
spray_warnings(spray_alloc)
set_target_properties(spray_alloc PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(spray_alloc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

add_library(spray_alloc_counter OBJECT alloc_counter_hooks.cpp)
spray_warnings(spray_alloc_counter)
set_target_properties(spray_alloc_counter PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(spray_alloc_counter PUBLIC spray_alloc)

spray_unit_test(spray_alloc_heap_allocation_counter_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test/heap_allocation_counter_test.cpp
  LIBS spray_alloc_counter)
