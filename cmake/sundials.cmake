# SUNDIALS, built here from Debian's source package of the installed version (docs/dependencies.md
# says why: Debian 12's binary package is compiled without optimisation).
#
# At the first configure of a build tree, cmake/sundials-source.sh fetches and unpacks
# `apt-get source sundials=<the installed libsundials-dev's version>`, and the parts droptest uses
# (CVODES, the serial vector, the dense matrix and linear solver) are built static with -O2 and
# installed under DROPTEST_SUNDIALS_DIR. Later configures and every rebuild find that install and
# build nothing again. -DDROPTEST_SYSTEM_SUNDIALS=ON links Debian's shared libraries instead.
#
# Sets DROPTEST_SUNDIALS_LIBS to the targets to link.

option(DROPTEST_SYSTEM_SUNDIALS "Link Debian's libsundials instead of one built from its source" OFF)
set(DROPTEST_SUNDIALS_DIR "${CMAKE_BINARY_DIR}/sundials" CACHE PATH
    "Where the SUNDIALS built from Debian's source package is kept (shared by build trees)")

# find_package remembers where it found SUNDIALS in SUNDIALS_DIR, and a remembered place wins
# over the paths it is given: each branch says where to look, so that a tree configured the
# other way before (or before this file existed) does not keep the other library.
if(DROPTEST_SYSTEM_SUNDIALS)
  unset(SUNDIALS_DIR CACHE)
  find_package(SUNDIALS 6.4 REQUIRED)          # libsundials-dev
  set(DROPTEST_SUNDIALS_LIBS SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared
      SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared)
  return()
endif()

execute_process(COMMAND dpkg-query -W "-f=\${Version}" libsundials-dev
                OUTPUT_VARIABLE _sundials_version RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0 OR _sundials_version STREQUAL "")
  message(FATAL_ERROR "SUNDIALS: libsundials-dev is not installed (`make deps` installs it); "
                      "its version names the source package to build")
endif()
set(_root "${DROPTEST_SUNDIALS_DIR}/${_sundials_version}")
set(_prefix "${_root}/install")

if(NOT EXISTS "${_prefix}/.complete")
  message(STATUS "SUNDIALS: building ${_sundials_version} from Debian's source package into ${_root}")
  file(MAKE_DIRECTORY "${_root}")
  execute_process(COMMAND sh "${PROJECT_SOURCE_DIR}/cmake/sundials-source.sh" "${_root}"
                          "${_sundials_version}"
                  RESULT_VARIABLE _rc OUTPUT_FILE "${_root}/source.log" ERROR_FILE "${_root}/source.log")
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "SUNDIALS: apt-get source sundials=${_sundials_version} failed; "
                        "see ${_root}/source.log, or configure with -DDROPTEST_SYSTEM_SUNDIALS=ON")
  endif()
  execute_process(
    COMMAND ${CMAKE_COMMAND} -S "${_root}/src" -B "${_root}/build" -G "${CMAKE_GENERATOR}"
            -DCMAKE_C_COMPILER=${CMAKE_C_COMPILER}
            -DCMAKE_BUILD_TYPE=Release "-DCMAKE_C_FLAGS_RELEASE=-O2 -DNDEBUG"
            -DCMAKE_INSTALL_PREFIX=${_prefix} -DCMAKE_INSTALL_LIBDIR=lib
            -DCMAKE_POSITION_INDEPENDENT_CODE=ON
            -DBUILD_SHARED_LIBS=OFF -DBUILD_STATIC_LIBS=ON
            -DBUILD_ARKODE=OFF -DBUILD_CVODE=OFF -DBUILD_CVODES=ON -DBUILD_IDA=OFF
            -DBUILD_IDAS=OFF -DBUILD_KINSOL=OFF -DBUILD_FORTRAN_MODULE_INTERFACE=OFF
            -DEXAMPLES_ENABLE_C=OFF -DEXAMPLES_ENABLE_CXX=OFF -DEXAMPLES_INSTALL=OFF
            -DSUNDIALS_INDEX_SIZE=64 -DSUNDIALS_PRECISION=double
    RESULT_VARIABLE _rc OUTPUT_FILE "${_root}/build.log" ERROR_FILE "${_root}/build.log")
  if(_rc EQUAL 0)
    include(ProcessorCount)
    ProcessorCount(_jobs)
    execute_process(COMMAND ${CMAKE_COMMAND} --build "${_root}/build" -j ${_jobs} --target install
                    RESULT_VARIABLE _rc OUTPUT_FILE "${_root}/build.log" ERROR_FILE "${_root}/build.log")
  endif()
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "SUNDIALS: building ${_sundials_version} failed; see ${_root}/build.log")
  endif()
  file(TOUCH "${_prefix}/.complete")
endif()

set(SUNDIALS_DIR "${_prefix}/lib/cmake/sundials" CACHE PATH "SUNDIALS' CMake config" FORCE)
find_package(SUNDIALS 6.4 REQUIRED CONFIG PATHS "${_prefix}" NO_DEFAULT_PATH)
get_target_property(_cvodes SUNDIALS::cvodes_static LOCATION)
string(FIND "${_cvodes}" "${_prefix}/" _at)
if(NOT _at EQUAL 0)
  message(FATAL_ERROR "SUNDIALS: found ${_cvodes}, not the build in ${_prefix}")
endif()
set(DROPTEST_SUNDIALS_LIBS SUNDIALS::cvodes_static SUNDIALS::nvecserial_static
    SUNDIALS::sunmatrixdense_static SUNDIALS::sunlinsoldense_static)
message(STATUS "SUNDIALS: ${_sundials_version}, -O2, static, from ${_prefix}")
