# mantafsi_render: snapshot in, image out. Sees only the engine's plain data types, plus
# OSMesa (software off-screen OpenGL) and libpng.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(PNG REQUIRED)

file(GLOB_RECURSE MANTAFSI_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(mantafsi_render STATIC ${MANTAFSI_RENDER_SOURCES})
target_include_directories(mantafsi_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mantafsi_render
    PUBLIC mantafsi_engine_types
    PRIVATE mantafsi_options PkgConfig::OSMESA PNG::PNG)
