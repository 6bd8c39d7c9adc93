# Pin the Python interpreter to Debian's /usr/bin/python3 (YADE's interpreter)
# unless the user overrides it, then find pybind11 (Debian's CONFIG package).

set(ROCKSCOUR_PYTHON "/usr/bin/python3" CACHE FILEPATH
  "Python interpreter the _core module is built for (YADE's interpreter)")

# Set the hint variables of every FindPython flavour pybind11 might use
# (classic FindPythonInterp/PythonLibsNew and FindPython/FindPython3), so a
# pyenv/conda python3 earlier on PATH is never picked up.
foreach(_v PYTHON_EXECUTABLE Python_EXECUTABLE Python3_EXECUTABLE)
  if(NOT DEFINED ${_v})
    set(${_v} "${ROCKSCOUR_PYTHON}" CACHE FILEPATH "Python interpreter (rockscour default)")
  endif()
endforeach()
if(NOT EXISTS "${PYTHON_EXECUTABLE}")
  message(FATAL_ERROR "rockscour: Python interpreter '${PYTHON_EXECUTABLE}' does not exist. "
    "Install python3-dev (Debian) or pass -DPYTHON_EXECUTABLE=/path/to/python3.")
endif()

find_package(pybind11 CONFIG REQUIRED)

# Report what pybind11 actually resolved (classic mode sets PYTHON_*,
# FindPython mode sets Python_*).
if(DEFINED PYTHON_VERSION_STRING AND PYTHON_VERSION_STRING)
  set(_rs_pyver "${PYTHON_VERSION_STRING}")
  set(_rs_pyinc "${PYTHON_INCLUDE_DIRS}")
  set(_rs_pyexe "${PYTHON_EXECUTABLE}")
elseif(DEFINED Python_VERSION)
  set(_rs_pyver "${Python_VERSION}")
  set(_rs_pyinc "${Python_INCLUDE_DIRS}")
  set(_rs_pyexe "${Python_EXECUTABLE}")
endif()
message(STATUS "rockscour: pybind11 ${pybind11_VERSION}, Python ${_rs_pyver} "
  "(${_rs_pyexe}), headers ${_rs_pyinc}")
if(NOT _rs_pyexe STREQUAL ROCKSCOUR_PYTHON)
  message(WARNING "rockscour: building _core for ${_rs_pyexe}, not ${ROCKSCOUR_PYTHON}; "
    "YADE will not be able to import it unless they are the same interpreter.")
endif()
