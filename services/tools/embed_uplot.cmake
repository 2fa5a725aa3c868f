# Writes a C++ header with uPlot's script and style sheet (from the HMI's npm packages) as string
# literals, so `cdpr report` inlines them and its HTML stays self-contained.
#   cmake -DJS=uPlot.iife.min.js -DCSS=uPlot.min.css -DOUT=uplot_assets.hpp -P embed_uplot.cmake
file(READ ${JS} js)
file(READ ${CSS} css)
foreach(text js css)
  string(FIND "${${text}}" ")UPLOT\"" clash)
  if(NOT clash EQUAL -1)
    message(FATAL_ERROR "${text} holds the raw string delimiter )UPLOT\"")
  endif()
  string(FIND "${${text}}" "</script" clash)
  if(NOT clash EQUAL -1)
    message(FATAL_ERROR "${text} holds </script, it cannot be inlined")
  endif()
endforeach()
file(WRITE ${OUT}.tmp "#pragma once\n// Generated from the uplot npm package by embed_uplot.cmake. Do not edit.\n#pragma GCC system_header\n#include <string_view>\n"
  "namespace cdpr::tools {\n"
  "inline constexpr std::string_view kUplotScript = R\"UPLOT(${js})UPLOT\";\n"
  "inline constexpr std::string_view kUplotStyle = R\"UPLOT(${css})UPLOT\";\n"
  "}  // namespace cdpr::tools\n")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
