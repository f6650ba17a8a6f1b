# Tests: one executable per module, each test named after the law it checks (cmocka, run by
# ctest). The CLI is tested as a user runs it, by tests/cli.sh.
find_package(cmocka CONFIG REQUIRED)   # libcmocka-dev

# droptest_test(NAME LIBRARY...): each test links the least it needs, so that the build keeps
# the layers: the core's tests droptest_core alone, the store's droptest_store (db/ and core/),
# the file readers' droptest_host (lua/).
function(droptest_test name)
  if(NOT ARGN)
    message(FATAL_ERROR "droptest_test(${name} LIBRARY...): name the libraries it links")
  endif()
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE ${ARGN} ${CMOCKA_LIBRARIES})
  target_include_directories(${name} PRIVATE ${CMOCKA_INCLUDE_DIR})
  target_compile_definitions(${name} PRIVATE
    DROPTEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DROPTEST_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name})
endfunction()

# The paper gear and rig for the tests of core/ and db/ (fixture.h): read once at build time by
# lua/'s readers (fixture_gen), so that those tests need neither lua/ nor Lua.
add_executable(fixture_gen fixture_gen.c)
target_link_libraries(fixture_gen PRIVATE droptest_host)
target_compile_definitions(fixture_gen PRIVATE DROPTEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/paper_fixture.c
  COMMAND fixture_gen ${CMAKE_CURRENT_BINARY_DIR}/paper_fixture.c
  DEPENDS fixture_gen ${PROJECT_SOURCE_DIR}/campaigns/gears/paper_mlg.lua
          ${PROJECT_SOURCE_DIR}/campaigns/rigs/paper_rig.lua
  COMMENT "Reading the paper gear and rig for the core tests"
  VERBATIM)
add_library(droptest_fixture STATIC fixture.c ${CMAKE_CURRENT_BINARY_DIR}/paper_fixture.c)
target_include_directories(droptest_fixture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(droptest_fixture PUBLIC droptest_core)

droptest_test(test_table droptest_core)
droptest_test(test_units droptest_core)
droptest_test(test_strut droptest_core)
droptest_test(test_drop droptest_fixture droptest_core)
droptest_test(test_gearfile droptest_host droptest_fixture)
droptest_test(test_store droptest_store droptest_fixture droptest_core)
target_include_directories(test_store PRIVATE ${PROJECT_SOURCE_DIR}/db/raw) # the connection
droptest_test(test_rig droptest_fixture droptest_core)
droptest_test(test_calibrate droptest_fixture droptest_core)
droptest_test(test_twin droptest_fixture droptest_core)
droptest_test(test_bench droptest_fixture droptest_core)
droptest_test(test_pin droptest_host)      # the paper's files through the real readers
droptest_test(test_fieldtab droptest_host) # the tables against the readers and the docs
droptest_test(test_report_plan droptest_store droptest_core)
target_include_directories(test_report_plan PRIVATE ${PROJECT_SOURCE_DIR}/db/raw) # the connection
droptest_test(test_histcodec droptest_store droptest_fixture droptest_core)
droptest_test(test_modbus droptest_host) # the register map: its encodings and its reader

# The fuzz targets' seeds and regression files, fed to each target (tests/fuzz/).
add_subdirectory(fuzz)

add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli.sh $<TARGET_FILE:droptest>
         ${PROJECT_SOURCE_DIR})

add_test(NAME report COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report.sh $<TARGET_FILE:droptest>
         ${PROJECT_SOURCE_DIR})
add_test(NAME docs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs.sh ${PROJECT_SOURCE_DIR})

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

# A campaign in shards (run --shard) merged (droptest merge): the same runs and figures as in one
# process, a shard killed and resumed, a merge again adding nothing, shards refused.
add_test(NAME shards COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/shards.sh $<TARGET_FILE:droptest>
         ${PROJECT_SOURCE_DIR})

# What a run keeps of its history (--history, the plan's history field), a metrics-only run's
# bytes, and the progress lines of a campaign's phases on a terminal.
add_test(NAME history COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/history.sh $<TARGET_FILE:droptest>
         ${PROJECT_SOURCE_DIR})
add_test(NAME jobs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/jobs.sh $<TARGET_FILE:droptest>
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

# Unit tests of parts that had none (tests/test_solver.c, test_metrics.c: core/ alone, so they
# link the core library only; test_sandbox.c, test_pool.c, test_fields.c: the host's).
droptest_test(test_solver droptest_core)
droptest_test(test_metrics droptest_core)
droptest_test(test_sandbox droptest_host)
droptest_test(test_pool droptest_host)
droptest_test(test_fields droptest_host)

# The modbus driver against droptest emulate on the loopback (docs/bench.md): needs libmodbus
# (the build's) and a free loopback port, nothing else.
add_test(NAME modbus COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/modbus.sh $<TARGET_FILE:droptest>
         ${PROJECT_SOURCE_DIR})
# droptest slurm on a real one-node Slurm cluster that the test starts and stops (as root; the
# Debian packages slurm-wlm and munge, which make test installs): a sweep in 4 shards merged
# into one store, the same as in one process; a task cancelled and its shard resubmitted.
add_test(NAME slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm.sh $<TARGET_FILE:droptest>
         ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm PROPERTIES RUN_SERIAL TRUE)
add_test(NAME units COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/units.sh $<TARGET_FILE:droptest>
         ${PROJECT_SOURCE_DIR})
add_test(NAME diff COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/diff.sh $<TARGET_FILE:droptest>
         ${PROJECT_SOURCE_DIR})
