#!/usr/bin/env python3
"""Regenerates services/core/src/trajectory/builtin_program_texts.{hpp,cpp} from deploy/programs."""
import os
root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..")
names = ["romp-test-trajectory", "rowc-test-line", "rowc-cleaning", "romp-pick-place"]
ident = lambda n: "k" + "".join(w.capitalize() for w in n.split("-"))
out = ["// Generated from deploy/programs/*.ngc: the embedded text of the built-in programs.",
       "// Regenerate after editing a program file (tests/unit/trajectory/builtin_programs_test.cpp checks).",
       '#include "builtin_program_texts.hpp"', "", "namespace cdpr::detail {", ""]
for n in names:
    txt = open(os.path.join(root, "deploy", "programs", n + ".ngc")).read()
    assert ')ngc"' not in txt
    out += ['const std::string_view %s = R"ngc(%s)ngc";' % (ident(n), txt), ""]
out.append("}  // namespace cdpr::detail")
src = os.path.join(root, "services", "core", "src", "trajectory")
open(os.path.join(src, "builtin_program_texts.cpp"), "w").write("\n".join(out) + "\n")
hdr = ["#pragma once", "// Embedded G-code of the built-in programs (generated, see builtin_program_texts.cpp).",
       "#include <string_view>", "", "namespace cdpr::detail {"]
hdr += ["extern const std::string_view %s;" % ident(n) for n in names]
hdr.append("}  // namespace cdpr::detail")
open(os.path.join(src, "builtin_program_texts.hpp"), "w").write("\n".join(hdr) + "\n")
