# Fuzz targets (docs/security.md, "Fuzzing"). Each target's source is linked twice: with
# regress.c into the test suite, which feeds it its seeds (tests/fuzz/TARGET/) and the inputs
# that once crashed it (tests/fuzz/regress/TARGET/); and, in a DROPTEST_FUZZ build, with
# libFuzzer (`make fuzz`).
# Extra seed folders after the target: the shipped files a target reads (campaigns/gears for the
# gear file), so that the seeds hold no copies of them.
function(droptest_fuzz target)
  set(src fuzz_${target}.c fuzz_file.c)
  list(TRANSFORM ARGN PREPEND ${PROJECT_SOURCE_DIR}/ OUTPUT_VARIABLE extra)
  add_executable(regress_${target} ${src} regress.c)
  target_link_libraries(regress_${target} PRIVATE droptest_host)
  target_compile_definitions(regress_${target} PRIVATE DROPTEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME fuzz_regress_${target}
           COMMAND regress_${target} ${CMAKE_CURRENT_SOURCE_DIR}/${target} ${extra}
                   ${CMAKE_CURRENT_SOURCE_DIR}/regress/${target})
  if(DROPTEST_FUZZ)
    add_executable(fuzz_${target} ${src})
    target_link_libraries(fuzz_${target} PRIVATE droptest_host)
    target_compile_definitions(fuzz_${target} PRIVATE DROPTEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
endfunction()

droptest_fuzz(gearfile campaigns/gears)
droptest_fuzz(rigfile campaigns/rigs)
droptest_fuzz(replay)
droptest_fuzz(campaign)
droptest_fuzz(sql)
# the sql verb's target reaches the connection as the verb does (db/raw/store_raw.h)
target_include_directories(regress_sql PRIVATE ${PROJECT_SOURCE_DIR}/db/raw)
if(DROPTEST_FUZZ)
  target_include_directories(fuzz_sql PRIVATE ${PROJECT_SOURCE_DIR}/db/raw)
endif()
droptest_fuzz(history)
