# Tests: one executable per module, each test named after the law it checks (cmocka, run by
# ctest). The CLI is tested as a user runs it, by tests/cli.sh.
find_package(cmocka CONFIG REQUIRED)   # libcmocka-dev

function(droptest_test name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE droptest_host ${CMOCKA_LIBRARIES})
  target_include_directories(${name} PRIVATE ${CMOCKA_INCLUDE_DIR})
  target_compile_definitions(${name} PRIVATE
    DROPTEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DROPTEST_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name})
endfunction()

droptest_test(test_table)
droptest_test(test_strut)
droptest_test(test_drop)
droptest_test(test_gearfile)
droptest_test(test_store)
droptest_test(test_rig)
droptest_test(test_calibrate)
droptest_test(test_bench)
droptest_test(test_histcodec)

# The fuzz targets' seeds and regression files, fed to each target (tests/fuzz/).
add_subdirectory(fuzz)

add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli.sh $<TARGET_FILE:droptest>
         ${PROJECT_SOURCE_DIR})

add_test(NAME outputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/outputs.sh $<TARGET_FILE:droptest>
         ${PROJECT_SOURCE_DIR})

add_executable(bench_drop perf/bench_drop.c)
target_link_libraries(bench_drop PRIVATE droptest_host)
target_compile_definitions(bench_drop PRIVATE DROPTEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_sim perf/bench_sim.c)
target_link_libraries(bench_sim PRIVATE droptest_host)
target_compile_definitions(bench_sim PRIVATE DROPTEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_store perf/bench_store.c)
target_link_libraries(bench_store PRIVATE droptest_host)
target_compile_definitions(bench_store PRIVATE DROPTEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_test(NAME campaign COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/campaign.sh $<TARGET_FILE:droptest>
         ${PROJECT_SOURCE_DIR})

add_executable(bench_campaign perf/bench_campaign.c)
target_link_libraries(bench_campaign PRIVATE droptest_host)
target_compile_definitions(bench_campaign PRIVATE DROPTEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Diagrams and the HTML report (tests/plot.sh): the plot verb's kinds, devices and refusals,
# and the campaign report opened in headless Chromium, whose screenshot png_probe reads.
find_package(PNG)   # libpng-dev, installed by make test
if(PNG_FOUND)
  add_executable(png_probe png_probe.c)
  target_link_libraries(png_probe PRIVATE PNG::PNG)
  add_test(NAME plot COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plot.sh $<TARGET_FILE:droptest>
           ${PROJECT_SOURCE_DIR} $<TARGET_FILE:png_probe>)
else()
  add_test(NAME plot COMMAND sh -c "echo 'libpng-dev is missing: make test installs it'; exit 1")
endif()
