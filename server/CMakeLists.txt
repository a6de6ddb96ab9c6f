find_package(nlohmann_json 3.10 REQUIRED)

# Embed the case schema and example cases so the binary works from any directory.
set(MANTAFSI_SCHEMA_DIR ${PROJECT_SOURCE_DIR}/schema)
file(GLOB MANTAFSI_EXAMPLES CONFIGURE_DEPENDS ${MANTAFSI_SCHEMA_DIR}/examples/*.json)
string(REPLACE ";" "|" MANTAFSI_EXAMPLES_ARG "${MANTAFSI_EXAMPLES}")
set(MANTAFSI_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/EmbeddedResources.cpp)
add_custom_command(
    OUTPUT ${MANTAFSI_EMBEDDED}
    COMMAND ${CMAKE_COMMAND} -DOUT=${MANTAFSI_EMBEDDED} -DSCHEMA=${MANTAFSI_SCHEMA_DIR}/case.schema.json
            -DEXAMPLES=${MANTAFSI_EXAMPLES_ARG} -P ${PROJECT_SOURCE_DIR}/cmake/Embed.cmake
    DEPENDS ${MANTAFSI_SCHEMA_DIR}/case.schema.json ${MANTAFSI_EXAMPLES} ${PROJECT_SOURCE_DIR}/cmake/Embed.cmake
    COMMENT "Embedding case schema and examples"
    VERBATIM)

# mantafsi_caseio: the one place where case JSON becomes the engine's case model.
file(GLOB MANTAFSI_CASEIO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/caseio/src/*.cpp)
add_library(mantafsi_caseio STATIC ${MANTAFSI_CASEIO_SOURCES} ${MANTAFSI_EMBEDDED})
target_include_directories(mantafsi_caseio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/caseio/include)
target_link_libraries(mantafsi_caseio PUBLIC mantafsi_model nlohmann_json::nlohmann_json PRIVATE mantafsi_options)

# The command-line program.
find_package(CLI11 REQUIRED)
file(GLOB MANTAFSI_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(mantafsi ${MANTAFSI_CLI_SOURCES})
target_link_libraries(mantafsi PRIVATE mantafsi_caseio CLI11::CLI11 mantafsi_options)
target_compile_definitions(mantafsi PRIVATE MANTAFSI_VERSION="${PROJECT_VERSION}")
