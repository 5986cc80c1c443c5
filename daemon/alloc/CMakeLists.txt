# Heap-allocation counting hooks (replacement operator new/delete, glibc malloc interposition).
# An OBJECT library: link it into EXECUTABLES only (spray-rigd, tests, benchmarks) - see the
# comment at the top of alloc_counter_hooks.cpp for why. The counters themselves are in
# spray_daemon (heap_allocation_counter.cpp), so a target linking this must also link spray_daemon.
add_library(spray_alloc_counter OBJECT alloc_counter_hooks.cpp)
spray_warnings(spray_alloc_counter)
set_target_properties(spray_alloc_counter PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(spray_alloc_counter PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../include)
