# mantafsi_engine_types: plain data shared with render/ (no solver headers, no Eigen).
add_library(mantafsi_engine_types INTERFACE)
target_include_directories(mantafsi_engine_types INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/types/include)

# One static library per engine module (src/<module>/*.cpp), so a module can be built and
# tested on its own. None links an HTTP, SQL, JSON or GL library. Those libraries' headers
# are installed system-wide, so the engine's own sources see forbidden/ first: it shadows
# them with headers that #error, which makes a wrong include a compile error.
set(MANTAFSI_ENGINE_FORBIDDEN_DIR ${CMAKE_CURRENT_SOURCE_DIR}/forbidden CACHE INTERNAL "")
function(mantafsi_engine_module name)
    file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/*.cpp)
    set(target mantafsi_${name})
    if(sources)
        add_library(${target} STATIC ${sources})
        target_link_libraries(${target} PRIVATE mantafsi_options)
        target_include_directories(${target} BEFORE PRIVATE ${MANTAFSI_ENGINE_FORBIDDEN_DIR})
        set(scope PUBLIC)
    else()
        add_library(${target} INTERFACE)
        set(scope INTERFACE)
    endif()
    target_include_directories(${target} ${scope} ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(${target} ${scope} mantafsi_engine_types Eigen3::Eigen OpenMP::OpenMP_CXX ${ARGN})
    target_compile_definitions(${target} ${scope} EIGEN_MPL2_ONLY)
endfunction()

mantafsi_engine_module(core)
mantafsi_engine_module(geometry mantafsi_core mantafsi_model)
mantafsi_engine_module(panel mantafsi_core mantafsi_geometry ${LAPACK_LIBRARIES})
mantafsi_engine_module(vortex mantafsi_core)
mantafsi_engine_module(structure mantafsi_core)
mantafsi_engine_module(model mantafsi_core)
mantafsi_engine_module(interface mantafsi_core)
mantafsi_engine_module(coupling mantafsi_core mantafsi_geometry mantafsi_panel mantafsi_vortex
                       mantafsi_structure mantafsi_model mantafsi_interface)

add_library(mantafsi_engine INTERFACE)
target_link_libraries(mantafsi_engine INTERFACE mantafsi_coupling)

# The vortex kernels' and the panel far field's hot loops rely on if-converted selects and packed
# sqrt: allow the compiler to vectorise them (no FP traps or errno are used anywhere in the engine).
target_compile_options(mantafsi_vortex PRIVATE -fno-trapping-math -fno-math-errno)
target_compile_options(mantafsi_panel PRIVATE -fno-trapping-math -fno-math-errno)
