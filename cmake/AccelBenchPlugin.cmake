# accelbench_add_plugin(NAME <name> SOURCES <src>... [LIBS <lib>...])
#
# Builds an AccelBench plugin: a shared library (MODULE) <name>.so from sources that register
# accelerators with ACCELBENCH_REGISTER_ACCELERATOR, exactly as in-tree ones do. The library
# links only AccelBench's headers (AccelBench::plugin_api, which defines ACCELBENCH_PLUGIN so
# the macro exports the plugin entry points); AccelBench's own symbols are resolved from the
# `accelbench` executable when it loads the plugin:
#   accelbench conformance --plugin ./<name>.so
# LIBS are extra libraries the plugin itself needs (they are linked into the plugin).
function(accelbench_add_plugin)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_NAME OR NOT ARG_SOURCES)
    message(FATAL_ERROR "accelbench_add_plugin needs NAME and SOURCES")
  endif()
  add_library(${ARG_NAME} MODULE ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE AccelBench::plugin_api ${ARG_LIBS})
  set_target_properties(${ARG_NAME} PROPERTIES PREFIX "" SUFFIX ".so" CXX_EXTENSIONS OFF)
endfunction()
