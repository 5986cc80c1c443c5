# spray_dds: the daemon's DDS topics (Cyclone DDS C API). Depends only on the plain structs in
# daemon/include (telemetry_types.hpp, fault_ids.hpp), Cyclone, spdlog and fmt — not spray_daemon.
find_package(CycloneDDS 0.10 REQUIRED)

# idlc's INTERFACE library compiles the generated .c into every user: wrap it in one STATIC lib.
idlc_generate(TARGET spray_rig_idl_gen FILES ${CMAKE_CURRENT_SOURCE_DIR}/idl/spray_rig.idl
              WARNINGS no-implicit-extensibility)
add_library(spray_rig_idl STATIC)
# PRIVATE: the generated .c must not propagate to users; its include dir must.
target_link_libraries(spray_rig_idl PRIVATE spray_rig_idl_gen PUBLIC CycloneDDS::ddsc)
target_include_directories(spray_rig_idl PUBLIC
  $<TARGET_PROPERTY:spray_rig_idl_gen,INTERFACE_INCLUDE_DIRECTORIES>)
set_target_properties(spray_rig_idl PROPERTIES POSITION_INDEPENDENT_CODE ON LINKER_LANGUAGE C)

spray_library(spray_dds DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS spray_rig_idl CycloneDDS::ddsc fmt::fmt
  PRIVATE_LIBS spdlog::spdlog)
target_include_directories(spray_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../include)
