# Dependencies point one way: engine sources cannot include HTTP, SQL, JSON or GL headers.
# Each probe is compiled exactly like an engine source (forbidden/ first on the include path);
# the control probe, including Eigen, must build, and every forbidden probe must fail.
function(mantafsi_layering_probe name header expectFailure)
    set(src ${CMAKE_CURRENT_BINARY_DIR}/${name}.cpp)
    file(WRITE ${src} "#include <${header}>\nint ${name}() { return 0; }\n")
    add_library(${name} OBJECT EXCLUDE_FROM_ALL ${src})
    target_include_directories(${name} BEFORE PRIVATE ${MANTAFSI_ENGINE_FORBIDDEN_DIR})
    target_link_libraries(${name} PRIVATE mantafsi_core mantafsi_options)
    add_test(NAME Layering.${name} COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target ${name})
    # One build of the tree at a time: ninja does not share a build directory.
    set_tests_properties(Layering.${name} PROPERTIES WILL_FAIL ${expectFailure} LABELS unit RESOURCE_LOCK build-tree)
endfunction()

mantafsi_layering_probe(EngineMayIncludeEigen Eigen/Core FALSE)
mantafsi_layering_probe(EngineCannotIncludeJson nlohmann/json.hpp TRUE)
mantafsi_layering_probe(EngineCannotIncludeSqlite sqlite3.h TRUE)
mantafsi_layering_probe(EngineCannotIncludeBeast boost/beast.hpp TRUE)
mantafsi_layering_probe(EngineCannotIncludeOsmesa GL/osmesa.h TRUE)
