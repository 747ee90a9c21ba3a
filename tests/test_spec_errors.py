"""Every way a spec can be wrong gives one SpecError whose message points at the place and says what is allowed.

Messages are pinned exactly: they are the user interface of the spec format. In the table, SPEC stands for
the path of the temporary file the text is written to.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from chaindyn_cli.errors import ChaindynError, SpecError
from chaindyn_cli.model.spec import ChainSpec, find_specs, load_spec, load_specs, parse_spec

COG_VECTOR = ", or vector (xcog_i, ycog_i, zcog_i) or a list [x, y, z] of numbers and parameter names"

GOOD = "name: {name}\nlinks: [{{}}, {{relation: par}}]\n"

# (id, YAML text, exact message with SPEC for the file path)
CASES: list[tuple[str, str, str]] = [
    (
        "yaml-unclosed-flow",
        "name: x\nlinks: [{}, {relation: par}\n",
        "SPEC:3:1: YAML syntax: the list opened with '[' at 2:8 is not closed: a ',' or ']' is missing before this",
    ),
    (
        "yaml-mapping-in-scalar",
        "name: a: b\nlinks: [{}]\n",
        (
            "SPEC:1:8: YAML syntax: a ': ' inside a value starts a mapping; put quotes around the value, or start "
            "the key on a new line"
        ),
    ),
    (
        "yaml-bad-indent",
        "name: x\nlinks:\n  - {}\n - {relation: par}\n",
        (
            "SPEC:4:2: YAML syntax: this line is indented differently from the entries of the block that starts at "
            "1:1; indent the keys of one mapping (and the '-' of one list) by the same number of spaces"
        ),
    ),
    (
        "yaml-tab-indent",
        "name: x\nlinks:\n\t- {}\n",
        "SPEC:3:1: YAML syntax: a tab character; YAML indents with spaces only",
    ),
    (
        "yaml-two-documents",
        "name: x\nlinks: [{}]\n---\nname: y\n",
        (
            "SPEC:3:1: YAML syntax: a second document (after '---') follows the one that starts at 1:1; a spec file "
            "holds one document"
        ),
    ),
    (
        "yaml-control-character",
        'name: x\ntitle: "a\x07"\nlinks: [{}]\n',
        "SPEC:2:10: YAML syntax: the character U+0007 (a control character) is not allowed in a spec; delete it",
    ),
    (
        "yaml-unclosed-mapping",
        "name: x\nlinks: [{}, {relation: par]\n",
        (
            "SPEC:2:27: YAML syntax: the mapping opened with '{' at 2:13 is not closed: a ',' or '}' is missing "
            "before this"
        ),
    ),
    (
        "yaml-extra-bracket",
        "name: x\nlinks: [{}]]\n",
        "SPEC:2:12: YAML syntax: this ']' closes no list or mapping (the block it is in starts at 1:1)",
    ),
    (
        "yaml-undefined-alias",
        "name: *x\nlinks: [{}]\n",
        "SPEC:1:7: YAML syntax: '*x' refers to an anchor '&x' that is not defined before it",
    ),
    (
        "yaml-unclosed-quote",
        "name: 'abc\nlinks: [{}]\n",
        "SPEC:3:1: YAML syntax: the quoted text at 1:7 has no closing quote",
    ),
    (
        "yaml-key-without-colon",
        "name: x\nlinks\n  - {}\n",
        "SPEC:4:1: YAML syntax: the key at 2:1 has no ':' after it",
    ),
    (
        "yaml-list-after-key",
        "name: x\nlinks: - {}\n",
        (
            "SPEC:2:8: YAML syntax: a '- ' list entry cannot follow a key on the same line; start the list on the "
            "next line, indented"
        ),
    ),
    (
        "yaml-bad-escape",
        'name: "a\\qb"\nlinks: [{}]\n',
        (
            "SPEC:1:10: YAML syntax: '\\q' is not an escape YAML knows inside double quotes; write '\\\\' for a "
            "backslash or use single quotes"
        ),
    ),
    (
        "yaml-duplicate-anchor",
        "name: &x a\ntitle: &x b\nlinks: [{}]\n",
        "SPEC:2:8: YAML syntax: the anchor '&x' is defined a second time (first at 1:7)",
    ),
    (
        "yaml-bad-first-character",
        "name: @x\nlinks: [{}]\n",
        "SPEC:1:7: YAML syntax: a value cannot begin with '@'; put quotes around it",
    ),
    (
        "yaml-too-deep",
        "links: " + "[" * 3000 + "\n",
        "SPEC: YAML syntax: nested too deeply to read",
    ),
    (
        "top-empty",
        "",
        (
            "SPEC: top level: must be a mapping with keys name, title, links, cog, inertia, armature, gravity, values, "
            "meta, got an empty document"
        ),
    ),
    (
        "top-comment-only",
        "# nothing here\n",
        (
            "SPEC: top level: must be a mapping with keys name, title, links, cog, inertia, armature, gravity, values, "
            "meta, got an empty document"
        ),
    ),
    (
        "top-list",
        "- name: x\n",
        "SPEC:1:1: top level: must be a mapping with keys name, title, links, cog, inertia, armature, gravity, values, "
        "meta, got a list",
    ),
    (
        "top-string",
        "dnepar2\n",
        (
            "SPEC:1:1: top level: must be a mapping with keys name, title, links, cog, inertia, armature, gravity, "
            "values, meta, got 'dnepar2'"
        ),
    ),
    (
        "links-missing",
        "name: x\n",
        "SPEC:1:1: links: missing (must be a list with one mapping per link, e.g. [{}, {relation: par}])",
    ),
    (
        "links-null",
        "name: x\nlinks:\n",
        "SPEC:2:7: links: must be a list with one mapping per link, got null",
    ),
    (
        "links-empty",
        "name: x\nlinks: []\n",
        "SPEC:2:8: links: must be a list with one mapping per link, got an empty list",
    ),
    (
        "links-mapping",
        "name: x\nlinks: {relation: par}\n",
        "SPEC:2:8: links: must be a list with one mapping per link, got a mapping",
    ),
    (
        "links-string",
        "name: x\nlinks: par perp\n",
        "SPEC:2:8: links: must be a list with one mapping per link, got 'par perp'",
    ),
    (
        "link-entry-string",
        "name: x\nlinks: [{}, par]\n",
        "SPEC:2:13: links[2]: must be a mapping with keys relation, parent, cog, offset, zero, axis, at, got 'par'",
    ),
    (
        "link-entry-null",
        "name: x\nlinks:\n  -\n  - {relation: par}\n",
        (
            "SPEC:3:4: links[1]: must be a mapping with keys relation, parent, cog, offset, zero, axis, at, got null "
            "(write {} for a "
            "link without keys)"
        ),
    ),
    (
        "link-entry-list",
        "name: x\nlinks: [{}, [par]]\n",
        "SPEC:2:13: links[2]: must be a mapping with keys relation, parent, cog, offset, zero, axis, at, got a list",
    ),
    (
        "relation-unknown",
        "name: x\nlinks: [{}, {relation: paralel}]\n",
        "SPEC:2:24: links[2].relation: must be one of par, perp, perpz, got 'paralel' (did you mean 'par'?)",
    ),
    (
        "relation-unknown-no-hint",
        "name: x\nlinks: [{}, {relation: twisted}]\n",
        "SPEC:2:24: links[2].relation: must be one of par, perp, perpz, got 'twisted'",
    ),
    (
        "relation-wrong-case",
        "name: x\nlinks: [{}, {relation: PERP}]\n",
        "SPEC:2:24: links[2].relation: must be one of par, perp, perpz, got 'PERP' (did you mean 'perp'?)",
    ),
    (
        "relation-number",
        "name: x\nlinks: [{}, {relation: 1}]\n",
        "SPEC:2:24: links[2].relation: must be one of par, perp, perpz, got 1",
    ),
    (
        "relation-null",
        "name: x\nlinks: [{}, {relation: }]\n",
        "SPEC:2:23: links[2].relation: must be one of par, perp, perpz, got null",
    ),
    (
        "relation-missing",
        "name: x\nlinks: [{}, {}]\n",
        "SPEC:2:13: links[2].relation: missing (must be one of par, perp, perpz)",
    ),
    (
        "relation-missing-block",
        "name: x\nlinks:\n  - {}\n  - parent: 1\n",
        "SPEC:4:5: links[2].relation: missing (must be one of par, perp, perpz)",
    ),
    (
        "relation-on-link-1",
        "name: x\nlinks: [{relation: sideways}, {relation: par}]\n",
        "SPEC:2:20: links[1].relation: must be one of par, perp, perpz, got 'sideways'",
    ),
    (
        "parent-string",
        "name: x\nlinks: [{}, {relation: par}, {relation: par, parent: one}]\n",
        "SPEC:2:54: links[3].parent: must be an integer, an earlier link (1..2), got 'one'",
    ),
    (
        "parent-float",
        "name: x\nlinks: [{}, {relation: par}, {relation: par, parent: 1.0}]\n",
        "SPEC:2:54: links[3].parent: must be an integer, an earlier link (1..2), got 1.0",
    ),
    (
        "parent-bool",
        "name: x\nlinks: [{}, {relation: par}, {relation: par, parent: true}]\n",
        "SPEC:2:54: links[3].parent: must be an integer, an earlier link (1..2), got true (a boolean)",
    ),
    (
        "parent-self",
        "name: x\nlinks: [{}, {relation: par}, {relation: par, parent: 3}]\n",
        "SPEC:2:54: links[3].parent: must be an earlier link (1..2), got 3",
    ),
    (
        "parent-later",
        "name: x\nlinks: [{}, {relation: par, parent: 3}, {relation: par}]\n",
        "SPEC:2:37: links[2].parent: must be an earlier link (1..1), got 3",
    ),
    (
        "parent-base",
        "name: x\nlinks: [{}, {relation: par, parent: 0}]\n",
        "SPEC:2:37: links[2].parent: must be an earlier link (1..1), got 0 (only link 1 sits on the base)",
    ),
    (
        "parent-negative",
        "name: x\nlinks: [{}, {relation: par, parent: -1}]\n",
        "SPEC:2:37: links[2].parent: must be an earlier link (1..1), got -1",
    ),
    (
        "parent-on-link-1",
        "name: x\nlinks: [{parent: 0}, {relation: par}]\n",
        "SPEC:2:18: links[1].parent: not allowed on link 1 (it sits on the base)",
    ),
    (
        "cog-string",
        "name: x\ncog: half\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:6: cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
        " or vector (xcog_i, ycog_i, zcog_i), got 'half'",
    ),
    (
        "cog-fraction-above-one",
        "name: x\ncog: 3/2\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:6: cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
        " or vector (xcog_i, ycog_i, zcog_i), got '3/2'",
    ),
    (
        "cog-fraction-by-zero",
        "name: x\ncog: 1/0\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:6: cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
        " or vector (xcog_i, ycog_i, zcog_i), got '1/0'",
    ),
    (
        "cog-above-one",
        "name: x\ncog: 1.5\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:6: cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
        " or vector (xcog_i, ycog_i, zcog_i), got 1.5",
    ),
    (
        "cog-negative",
        "name: x\ncog: -0.5\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:6: cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
        " or vector (xcog_i, ycog_i, zcog_i), got -0.5",
    ),
    (
        "cog-bool",
        "name: x\ncog: true\nlinks: [{}, {relation: par}]\n",
        (
            "SPEC:2:6: cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
            " or vector (xcog_i, ycog_i, zcog_i), got "
            "true (a boolean)"
        ),
    ),
    (
        "cog-null",
        "name: x\ncog:\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:5: cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
        " or vector (xcog_i, ycog_i, zcog_i), got null",
    ),
    (
        "cog-inf",
        "name: x\ncog: .inf\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:6: cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
        " or vector (xcog_i, ycog_i, zcog_i), got .inf",
    ),
    (
        "cog-nan",
        "name: x\ncog: .nan\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:6: cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
        " or vector (xcog_i, ycog_i, zcog_i), got .nan",
    ),
    (
        "cog-list",
        "name: x\ncog: [0.5]\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:6: cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
        " or vector (xcog_i, ycog_i, zcog_i), got a list",
    ),
    (
        "link-cog-above-one",
        "name: x\nlinks: [{cog: 2}, {relation: par}]\n",
        "SPEC:2:15: links[1].cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
        " or vector (xcog_i, ycog_i, zcog_i) or a list [x, y, z] of numbers and parameter names, got 2",
    ),
    (
        "link-cog-string",
        "name: x\nlinks: [{}, {relation: par, cog: end}]\n",
        (
            "SPEC:2:34: links[2].cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * "
            "L_i), or vector (xcog_i, ycog_i, zcog_i) or a list [x, y, z] of numbers and parameter names, got 'end'"
        ),
    ),
    (
        "armature-two",
        "name: x\narmature: 2\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:11: armature: must be 0 (no rotors) or 1 (each joint's rotor inertia Ia_i, reflected to the joint),"
        " got 2",
    ),
    (
        "armature-bool",
        "name: x\narmature: true\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:11: armature: must be 0 (no rotors) or 1 (each joint's rotor inertia Ia_i, reflected to the joint),"
        " got true (a boolean)",
    ),
    (
        "inertia-two",
        "name: x\ninertia: 2\nlinks: [{}, {relation: par}]\n",
        (
            "SPEC:2:10: inertia: must be 0 (point masses), 1 (diagonal inertia Ixx_i, Iyy_i, Izz_i ab"
            "out the COG) or full (also Ixy_i, Ixz_i, Iyz_i), got 2"
        ),
    ),
    (
        "inertia-bool",
        "name: x\ninertia: yes\nlinks: [{}, {relation: par}]\n",
        (
            "SPEC:2:10: inertia: must be 0 (point masses), 1 (diagonal inertia Ixx_i, Iyy_i, Izz_i ab"
            "out the COG) or full (also Ixy_i, Ixz_i, Iyz_i), got yes (a boolean)"
        ),
    ),
    (
        "inertia-float",
        "name: x\ninertia: 1.0\nlinks: [{}, {relation: par}]\n",
        (
            "SPEC:2:10: inertia: must be 0 (point masses), 1 (diagonal inertia Ixx_i, Iyy_i, Izz_i ab"
            "out the COG) or full (also Ixy_i, Ixz_i, Iyz_i), got 1.0"
        ),
    ),
    (
        "inertia-string",
        "name: x\ninertia: diagonal\nlinks: [{}, {relation: par}]\n",
        (
            "SPEC:2:10: inertia: must be 0 (point masses), 1 (diagonal inertia Ixx_i, Iyy_i, Izz_i ab"
            "out the COG) or full (also Ixy_i, Ixz_i, Iyz_i), got 'diagonal'"
        ),
    ),
    (
        "gravity-near-miss",
        "name: x\ngravity: gy\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:10: gravity: must be one of g_x, g_y, g_z, all, got 'gy' (did you mean 'g_y'?)",
    ),
    (
        "gravity-axis-alone",
        "name: x\ngravity: z\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:10: gravity: must be one of g_x, g_y, g_z, all, got 'z' (did you mean 'g_z'?)",
    ),
    (
        "gravity-wrong-case",
        "name: x\ngravity: ALL\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:10: gravity: must be one of g_x, g_y, g_z, all, got 'ALL' (did you mean 'all'?)",
    ),
    (
        "gravity-list",
        "name: x\ngravity: [g_x, g_y]\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:10: gravity: must be one of g_x, g_y, g_z, all, got a list",
    ),
    (
        "gravity-number",
        "name: x\ngravity: 9.81\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:10: gravity: must be one of g_x, g_y, g_z, all, got 9.81",
    ),
    (
        "unknown-top-key",
        "name: x\nlinkz: []\nlinks: [{}, {relation: par}]\n",
        (
            "SPEC:2:1: linkz: unknown key, allowed: name, title, links, cog, inertia, armature, gravity, values, meta "
            "(did you mean 'links'?)"
        ),
    ),
    (
        "unknown-top-key-no-hint",
        "name: x\ncolour: red\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:1: colour: unknown key, allowed: name, title, links, cog, inertia, armature, gravity, values, meta",
    ),
    (
        "unknown-top-key-date",
        "name: x\ndate: 21-Mar-2025\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:1: date: unknown key, allowed: name, title, links, cog, inertia, armature, gravity, values, meta",
    ),
    (
        "unknown-link-key",
        "name: x\nlinks: [{}, {relation: par, parnet: 1}]\n",
        "SPEC:2:29: links[2].parnet: unknown key, allowed: relation, parent, cog, offset, zero, axis, at (did "
        "you mean 'parent'?)",
    ),
    (
        "unknown-link-key-no-hint",
        "name: x\nlinks: [{}, {relation: par, mass: 2}]\n",
        "SPEC:2:29: links[2].mass: unknown key, allowed: relation, parent, cog, offset, zero, axis, at",
    ),
    (
        "unknown-meta-key",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {date: 21-Mar-2025}\n",
        "SPEC:3:8: meta.date: unknown key, allowed: mfilename, outfilename, datetime, source, joints, corrections (did "
        "you mean 'datetime'?)",
    ),
    (
        "unknown-meta-key-typo",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {mfilname: m}\n",
        "SPEC:3:8: meta.mfilname: unknown key, allowed: mfilename, outfilename, datetime, source, joints, corrections "
        "(did you mean 'mfilename'?)",
    ),
    (
        "name-missing",
        "links: [{}, {relation: par}]\n",
        "SPEC:1:1: name: missing (must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..')",
    ),
    (
        "name-null",
        "name:\nlinks: [{}, {relation: par}]\n",
        "SPEC:1:6: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got null",
    ),
    (
        "name-empty",
        "name: ''\nlinks: [{}, {relation: par}]\n",
        "SPEC:1:7: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got ''",
    ),
    (
        "name-slash",
        "name: a/b\nlinks: [{}, {relation: par}]\n",
        "SPEC:1:7: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got 'a/b'",
    ),
    (
        "name-backslash",
        "name: 'a\\b'\nlinks: [{}, {relation: par}]\n",
        "SPEC:1:7: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got 'a\\\\b'",
    ),
    (
        "name-dotdot",
        "name: ..\nlinks: [{}, {relation: par}]\n",
        "SPEC:1:7: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got '..'",
    ),
    (
        "name-dotdot-inside",
        "name: a..b\nlinks: [{}, {relation: par}]\n",
        "SPEC:1:7: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got 'a..b'",
    ),
    (
        "name-leading-dot",
        "name: .hidden\nlinks: [{}, {relation: par}]\n",
        "SPEC:1:7: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got '.hidden'",
    ),
    (
        "name-leading-dash",
        "name: -x\nlinks: [{}, {relation: par}]\n",
        "SPEC:1:7: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got '-x'",
    ),
    (
        "name-space",
        "name: two words\nlinks: [{}, {relation: par}]\n",
        "SPEC:1:7: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got 'two words'",
    ),
    (
        "name-number",
        "name: 3\nlinks: [{}, {relation: par}]\n",
        "SPEC:1:7: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got 3",
    ),
    (
        "name-list",
        "name: [a]\nlinks: [{}, {relation: par}]\n",
        "SPEC:1:7: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got a list",
    ),
    (
        "title-number",
        "name: x\ntitle: 3\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:8: title: must be a non-empty string, got 3",
    ),
    (
        "title-empty",
        "name: x\ntitle: ''\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:8: title: must be a non-empty string, got ''",
    ),
    (
        "title-list",
        "name: x\ntitle: [perp, par]\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:8: title: must be a non-empty string, got a list",
    ),
    (
        "meta-list",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: [a]\n",
        "SPEC:3:7: meta: must be a mapping with keys mfilename, outfilename, datetime, source, joints, corrections, "
        "got a list",
    ),
    (
        "meta-string",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: mar21\n",
        "SPEC:3:7: meta: must be a mapping with keys mfilename, outfilename, datetime, source, joints, corrections, "
        "got 'mar21'",
    ),
    (
        "meta-mfilename-number",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {mfilename: 21}\n",
        "SPEC:3:19: meta.mfilename: must be a string, got 21",
    ),
    (
        "meta-outfilename-null",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {outfilename: }\n",
        "SPEC:3:20: meta.outfilename: must be a string, got null",
    ),
    (
        "meta-datetime-number",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {datetime: 20250321}\n",
        "SPEC:3:18: meta.datetime: must be a string such as 21-Mar-2025 17:33:00, got 20250321",
    ),
    (
        "meta-datetime-list",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {datetime: [21-Mar-2025]}\n",
        "SPEC:3:18: meta.datetime: must be a string such as 21-Mar-2025 17:33:00, got a list",
    ),
    (
        "meta-corrections-string",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {corrections: B11 is wrong}\n",
        "SPEC:3:21: meta.corrections: must be a list of non-empty strings (one note per wrong published entry), "
        "got 'B11 is wrong'",
    ),
    (
        "meta-corrections-items",
        "name: x\nlinks: [{}, {relation: par}]\nmeta:\n  corrections:\n    - ''\n    - 3\n",
        "SPEC:5:7: meta.corrections[1]: must be a non-empty string, got ''\n"
        "SPEC:6:7: meta.corrections[2]: must be a non-empty string, got 3",
    ),
    (  # a lone $ stopped the rendering with a traceback; an unpaired brace in the math stops every reader
        "meta-corrections-math",
        "name: x\nlinks: [{}, {relation: par}]\nmeta:\n  corrections:\n    - 'M(1,1) costs $5'\n"
        "    - 'B(1,1): ${L_1$ and $\\{x\\}$'\n",
        "SPEC:5:7: meta.corrections[1]: an odd number of $: each piece of math is $...$ (write the word 'dollars'"
        " for the currency)\n"
        "SPEC:6:7: meta.corrections[2]: unbalanced braces in the math ${L_1$",
    ),
    (  # pdflatex cannot set it: derive --pdf failed after the whole derivation, as for a title
        "meta-corrections-untypesettable",
        "name: x\nlinks: [{}, {relation: par}]\nmeta:\n  corrections:\n    - 'B(1,1), \u4e2d\u6587 note'\n"
        "    - 'M(1,2): $\\alpha$ \u2225 $x$'\n",
        "SPEC:5:7: meta.corrections[1]: '\u4e2d' (U+4E2D) is not in the fonts pdflatex uses; write it in Latin"
        " letters\n"
        "SPEC:6:7: meta.corrections[2]: '\u2225' (U+2225) is not in the fonts pdflatex uses; write it in Latin letters",
    ),
    (  # TeX's "Missing { inserted": a ^ or _ with nothing after it (\_ is an underscore, and may end it)
        "meta-corrections-math-dangling-script",
        "name: x\nlinks: [{}, {relation: par}]\nmeta:\n  corrections:\n    - 'B(1,1): $L_1^ $, $a\\_$'\n"
        "    - 'C(2,1): $x_$'\n",
        "SPEC:5:7: meta.corrections[1]: the math $L_1^ $ ends in '^', with nothing to raise or lower (write x^2,"
        " x_{1})\n"
        "SPEC:6:7: meta.corrections[2]: the math $x_$ ends in '_', with nothing to raise or lower (write x^2, x_{1})",
    ),
    (
        "meta-datetime-iso",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {datetime: 2025-03-21 17:33:00}\n",
        (
            "SPEC:3:18: meta.datetime: must look like 21-Mar-2025 17:33:00 (day-month-year hours:minutes:seconds, "
            "UTC), got '2025-03-21 17:33:00'; write 21-Mar-2025 17:33:00"
        ),
    ),
    (
        "meta-datetime-iso-day",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {datetime: 2025-03-21}\n",
        (
            "SPEC:3:18: meta.datetime: must look like 21-Mar-2025 17:33:00 (day-month-year hours:minutes:seconds, "
            "UTC), got '2025-03-21'; write 21-Mar-2025 00:00:00"
        ),
    ),
    (
        "meta-datetime-words",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {datetime: yesterday}\n",
        (
            "SPEC:3:18: meta.datetime: must look like 21-Mar-2025 17:33:00 (day-month-year hours:minutes:seconds, "
            "UTC), got 'yesterday'"
        ),
    ),
    (  # \d took them: the header had a date pdflatex cannot typeset, the master's PDF failed
        "meta-datetime-digits-not-ascii",
        'name: x\nlinks: [{}, {relation: par}]\nmeta: {datetime: "\u0662\u0661-Mar-2025 17:33:00"}\n',
        (
            "SPEC:3:18: meta.datetime: must look like 21-Mar-2025 17:33:00 (day-month-year hours:minutes:seconds, "
            "UTC), got '\u0662\u0661-Mar-2025 17:33:00'"
        ),
    ),
    (
        "meta-datetime-digits-full-width",
        'name: x\nlinks: [{}, {relation: par}]\nmeta: {datetime: "21-Mar-\uff12\uff10\uff12\uff15 17:33:00"}\n',
        (
            "SPEC:3:18: meta.datetime: must look like 21-Mar-2025 17:33:00 (day-month-year hours:minutes:seconds, "
            "UTC), got '21-Mar-\uff12\uff10\uff12\uff15 17:33:00'"
        ),
    ),
    (  # a joint name goes into an exported URDF: U+0001 was written as is (no well-formed XML), a lone surrogate
        # stopped the export with a traceback
        "meta-joints-control-character",
        'name: x\nlinks: [{}, {relation: par}]\nmeta: {joints: "\\x01 b"}\n',
        "SPEC:3:16: meta.joints: '\\x01' (U+0001) is no character of text (a control character, a lone surrogate or"
        " a noncharacter), which the documents' UTF-8 or an exported URDF's XML cannot hold",
    ),
    (
        "meta-source-lone-surrogate",
        'name: x\nlinks: [{}, {relation: par}]\nmeta: {source: "arm\\ud800.urdf"}\n',
        "SPEC:3:16: meta.source: '\\ud800' (U+D800) is no character of text (a control character, a lone surrogate"
        " or a noncharacter), which the documents' UTF-8 or an exported URDF's XML cannot hold",
    ),
    (
        "meta-datetime-no-such-day",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {datetime: 29-Feb-2025 10:00:00}\n",
        "SPEC:3:18: meta.datetime: day 29 does not exist in Feb 2025, got '29-Feb-2025 10:00:00'",
    ),
    (
        "meta-datetime-month-case",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {datetime: 21-MAR-2025 10:00:00}\n",
        (
            "SPEC:3:18: meta.datetime: month 'MAR' must be one of Jan, Feb, Mar, Apr, May, Jun, Jul, Aug, Sep, Oct, "
            "Nov, Dec, got '21-MAR-2025 10:00:00'"
        ),
    ),
    (
        "meta-datetime-no-such-time",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {datetime: 21-Mar-2025 24:00:00}\n",
        "SPEC:3:18: meta.datetime: time 24:00:00 is not a time of day, got '21-Mar-2025 24:00:00'",
    ),
    (
        "meta-mfilename-two-lines",
        'name: x\nlinks: [{}, {relation: par}]\nmeta: {mfilename: "a\\nb"}\n',
        "SPEC:3:19: meta.mfilename: must be a single line of text (it is a header field), got 'a\\nb'",
    ),
    (
        "meta-outfilename-ends-verbatim",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {outfilename: 'x\\end{verbatim}'}\n",
        ("SPEC:3:21: meta.outfilename: must be a single line of text (it is a header field), got 'x\\\\end{verbatim}'"),
    ),
    (
        "meta-mfilename-too-long",
        "name: x\nlinks: [{}, {relation: par}]\nmeta: {mfilename: " + "m" * 1001 + "}\n",
        "SPEC:3:19: meta.mfilename: must be at most 1000 characters, got 1001",
    ),
    (
        "name-reserved-readme",
        "name: README\nlinks: [{}]\n",
        "SPEC:1:7: name: 'README' is reserved for the index of the folder (README.md); choose another name",
    ),
    (
        "name-reserved-readme-any-case",
        "name: readme\nlinks: [{}]\n",
        "SPEC:1:7: name: 'readme' is reserved for the index of the folder (README.md); choose another name",
    ),
    (
        "name-reserved-dynamics",
        "name: dynamics\nlinks: [{}]\n",
        (
            "SPEC:1:7: name: 'dynamics' is reserved for the master document of the folder (dynamics.tex); choose "
            "another name"
        ),
    ),
    (
        "name-reserved-folder-dynamics",
        "name: FOLDERdynamics\nlinks: [{}]\n",
        (
            "SPEC:1:7: name: 'FOLDERdynamics' is reserved for the master document of the folder "
            "(FOLDERdynamics.tex); choose another name"
        ),
    ),
    (
        "name-too-long",
        "name: " + "n" * 237 + "\nlinks: [{}]\n",
        "SPEC:1:7: name: must be at most 100 characters, got 237",
    ),
    (
        "name-long-shown-short",
        "name: '" + "x" * 50 + " y'\nlinks: [{}]\n",
        (
            "SPEC:1:7: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got "
            "'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx'... (52 characters)"
        ),
    ),
    (
        "title-too-long",
        "name: x\ntitle: " + "t" * 201 + "\nlinks: [{}]\n",
        "SPEC:2:8: title: must be at most 200 characters, got 201",
    ),
    (
        "links-too-many",
        "name: x\nlinks: [" + "{}, " * 1000 + "{}]\n",
        "SPEC:2:8: links: has 1001 links; a spec may have at most 1000",
    ),
    (
        "duplicate-top-key",
        "name: x\nlinks: [{}, {relation: par}]\nname: y\n",
        "SPEC:3:1: name: duplicate key (first given at 1:1)",
    ),
    (
        "duplicate-link-key",
        "name: x\nlinks: [{}, {relation: par, relation: perp}]\n",
        "SPEC:2:29: links[2].relation: duplicate key (first given at 2:14)",
    ),
    (
        "key-not-a-string",
        "name: x\nlinks: [{}, {relation: par}]\n? [a, b]\n: 1\n",
        "SPEC:3:3: top level keys: must be plain strings, got a list",
    ),
    (  # the products the equations form (L^2 m) would overflow a double: a traceback in the renderer before
        "values-too-large",
        "name: x\nlinks: [{}, {relation: par}]\nvalues: {L_1: 1.0e+160, m_1: -2.5e+51}\n",
        "SPEC:3:10: values.L_1: must be at most 1e50 in size (the equations' products would overflow), got 1e+160\n"
        "SPEC:3:25: values.m_1: must be at most 1e50 in size (the equations' products would overflow), got -2.5e+51",
    ),
    (
        "geometry-too-large",
        "name: x\nlinks: [{offset: 1.0e+160}, {relation: par, at: [0, 2.0e+99, 0]}]\n",
        "SPEC:2:18: links[1].offset: must be at most 1e50 in size (the equations' products would overflow), got"
        " 1e+160\n"
        "SPEC:2:53: links[2].at[2]: must be at most 1e50 in size (the equations' products would overflow), got 2e+99",
    ),
    (  # the mirror of 1e50: a value of 1e-400 overflowed the renderer (its quotient is no float), a traceback
        "values-too-small",
        "name: x\nlinks: [{}, {relation: par}]\nvalues: {L_1: 1e-400, m_1: '-1/3000000000000000000000000000000'}\n",
        "SPEC:3:10: values.L_1: must be 0 or at least 1e-50 in size (the equations' products would underflow), got"
        " 1e-400\n"
        "SPEC:3:23: values.m_1: must have at most 30 digits above and below the / each, got 1 and 31",
    ),
    (  # every place a number is read: cog (0 < 1e-999 <= 1 held), offset, zero, at:, a cog vector
        "geometry-too-small",
        "name: x\ncog: 1e-999\nlinks:\n  - {offset: 1e-999, cog: [0, 1e-51, 0]}\n"
        "  - {relation: par, zero: -1e-60, at: [0, 0.0000000000000000000000000000000000000000000000000001, 0]}\n",
        "SPEC:2:6: cog: must be 0 or at least 1e-50 in size (the equations' products would underflow), got 1e-999\n"
        "SPEC:4:14: links[1].offset: must be 0 or at least 1e-50 in size (the equations' products would underflow),"
        " got 1e-999\n"
        "SPEC:4:31: links[1].cog[2]: must be 0 or at least 1e-50 in size (the equations' products would underflow),"
        " got 1e-51\n"
        "SPEC:5:27: links[2].zero: must be 0 or at least 1e-50 in size (the equations' products would underflow),"
        " got -1e-60\n"
        "SPEC:5:43: links[2].at[2]: must be 0 or at least 1e-50 in size (the equations' products would underflow),"
        " got 1e-52",
    ),
    (  # 3000 digits stopped tex and json with a traceback, 4300 the loader (Python's int() limit) with no place
        "numbers-too-many-digits",
        "name: x\nlinks:\n  - {offset: 0." + "7" * 3000 + "}\n"
        "  - {relation: par, cog: 0.1000000000000000000000000000001, parent: 1" + "0" * 5000 + "}\n"
        "values: {L_1: 0." + "7" * 5000 + ", m_1: 2." + "0" * 5000 + "}\n",
        "SPEC:3:14: links[1].offset: must have at most 30 significant digits (a double holds 17), got 3000\n"
        "SPEC:4:26: links[2].cog: must have at most 30 significant digits (a double holds 17), got 31\n"
        "SPEC:4:69: links[2].parent: must be an integer, an earlier link (1..1), got"
        " 1000000000000000000000000000000000000000... (5001 characters)\n"
        "SPEC:5:10: values.L_1: must have at most 30 significant digits (a double holds 17), got 5000",
    ),
    (  # a tag is the problem, not the value under it: "must be a file stem ..., got 'x'" of a stem
        "unknown-tag",
        "name: !stem x\nlinks: [{}, {relation: par}]\n",
        "SPEC:1:7: name: must have no YAML tag (write it without !stem), got !stem 'x'",
    ),
    (
        "tag-on-a-title",
        "name: x\ntitle: !local hello\nlinks: [{}, {relation: par}]\n",
        "SPEC:2:8: title: must have no YAML tag (write it without !local), got !local 'hello'",
    ),
    (  # a tagged list, mapping or key was read as if untagged; a core tag that is no spec's value is a tag too
        "tags-on-lists-mappings-keys",
        "!k name: x\nlinks: !seq [{}, !m {relation: !!binary par, at: [0, !x 1, 0]}]\nvalues: {L_1: !n 0.5}\n",
        "SPEC:1:1: top level keys: must have no YAML tag (write it without !k), got !k 'name'\n"
        "SPEC:2:8: links: must have no YAML tag (write it without !seq), got !seq a list\n"
        "SPEC:2:18: links[2]: must have no YAML tag (write it without !m), got !m a mapping\n"
        "SPEC:2:32: links[2].relation: must have no YAML tag (write it without !!binary), got !!binary 'par'\n"
        "SPEC:2:54: links[2].at[2]: must have no YAML tag (write it without !x), got !x '1'\n"
        "SPEC:3:15: values.L_1: must have no YAML tag (write it without !n), got !n '0.5'",
    ),
    (  # YAML's own tags for the values a spec has are no problem; another error beside a tag is named too
        "core-tags-and-a-tag-beside-another-error",
        "name: !!str x\ninertia: !!int 1\nlinks: [{}, {relation: !!str par}]\nmeta: {corrections: [!c fine, '']}\n",
        "SPEC:4:22: meta.corrections[1]: must have no YAML tag (write it without !c), got !c 'fine'\n"
        "SPEC:4:31: meta.corrections[2]: must be a non-empty string, got ''",
    ),
    (  # sympy's printer makes trailing digits subscripts: the user's L1 printed as the length L_1
        "cog-prints-as-chaindyns-symbols",
        "name: x\nlinks:\n  - {}\n  - {relation: par, cog: [L1, m1, 0]}\n  - {relation: par, cog: [a1, theta1, 0]}\n",
        (
            "SPEC:4:27: links[2].cog[1]: "
            "'L1' prints as L_{1}, as the documents print L_1, the length of link 1; choose another name\n"
            "SPEC:4:31: links[2].cog[2]: "
            "'m1' prints as m_{1}, as the documents print m_1, the mass of link 1; choose another name\n"
            "SPEC:5:27: links[3].cog[1]: "
            "'a1' prints as a_{1}, as the documents print a_1, a grouped constant; choose another name\n"
            "SPEC:5:31: links[3].cog[2]: "
            "'theta1' prints as \\theta_{1}, as the documents print theta_1, the angle of joint 1; "
            "choose another name"
        ),
    ),
    (  # _ pieces subscripts, Greek names letters: s_12 as the sine of a sum, beta as the base parameters
        "cog-prints-as-shorthands-torque-beta",
        "name: x\nlinks: [{}, {relation: par, cog: [c_23, s_12, t1]}, {relation: par, cog: [tau_1, beta, 0]}]\n",
        (
            "SPEC:2:35: links[2].cog[1]: "
            "'c_23' prints as c_{23}, as the documents print the cosine of a joint angle or of a sum of "
            "them; choose another name\n"
            "SPEC:2:41: links[2].cog[2]: "
            "'s_12' prints as s_{12}, as the documents print the sine of a joint angle or of a sum of "
            "them; choose another name\n"
            "SPEC:2:47: links[2].cog[3]: "
            "'t1' prints as t_{1}, as the documents print t_1, a temporary; choose another name\n"
            "SPEC:2:75: links[3].cog[1]: "
            "'tau_1' prints as \\tau_{1}, as the documents print the torque at joint 1; choose another "
            "name\n"
            "SPEC:2:82: links[3].cog[2]: "
            "'beta' prints as \\beta, as the documents print the vector of base parameters; choose "
            "another name"
        ),
    ),
    (  # x_cog3 printed as link 3's xcog3, I_zz_3 (subscripts joined) as its Izz3
        "cog-prints-as-own-cog-and-inertia",
        "name: x\nlinks: [{}, {relation: par, cog: [x_cog3, I_zz_3, 0]}, {relation: par}]\ninertia: 1\n",
        (
            "SPEC:2:35: links[2].cog[1]: "
            "'x_cog3' prints as x_{cog3}, as the documents print xcog3, a coordinate of the COG of link "
            "3; choose another name\n"
            "SPEC:2:43: links[2].cog[2]: "
            "'I_zz_3' prints as I_{zz 3}, as the documents print Izz3, a moment of inertia of link 3; "
            "choose another name"
        ),
    ),
    (  # sympy's accents: thetadot1 printed as the rate of joint 1
        "offset-prints-as-a-rate",
        "name: x\nlinks: [{offset: thetadot1}]\n",
        (
            "SPEC:2:18: links[1].offset: "
            "'thetadot1' prints as \\dot{\\theta}_{1}, as the documents print thetad_1, the rate of joint "
            "1; choose another name"
        ),
    ),
    (  # chaindyn's own spellings the legend described as lengths, offsets, COGs of links 5..9 of 3
        "own-spelling-not-of-this-chain",
        "name: x\nlinks:\n  - {}\n  - {relation: par, cog: [L_9, d_5, 0]}\n"
        "  - {relation: par, cog: [xcog8, Izz9, Lcog7]}\n",
        (
            "SPEC:4:27: links[2].cog[1]: 'L_9' is chaindyn's name of the length of link 9, not so in this "
            "chain (its links are 1..3); choose another name\n"
            "SPEC:4:32: links[2].cog[2]: 'd_5' is chaindyn's name of the offset of joint 5, not so in this "
            "chain (its links are 1..3); choose another name\n"
            "SPEC:5:27: links[3].cog[1]: 'xcog8' is chaindyn's name of the x coordinate of the COG of link "
            "8, not so in this chain (its links are 1..3); choose another name\n"
            "SPEC:5:34: links[3].cog[2]: 'Izz9' is chaindyn's name of a moment of inertia of link 9, not so "
            "in this chain (its links are 1..3); choose another name\n"
            "SPEC:5:40: links[3].cog[3]: 'Lcog7' is chaindyn's name of the distance of the COG of link 7 "
            "from its joint, not so in this chain (its links are 1..3); choose another name"
        ),
    ),
    (  # own spellings of links the chain has, but not where link 2 has them (d_2 is no offset of link 2 ...)
        "own-spelling-out-of-place",
        "name: x\n"
        "links: [{offset: d_2}, {relation: par, cog: [ycog2, 0, Ixy2]}, {relation: par, at: [Lcog2, L_03, 0]}]\n"
        "inertia: 1\n",
        (
            "SPEC:2:18: links[1].offset: 'd_2' is chaindyn's name of the offset of joint 2, not so in this "
            "chain (links[2].offset is not d_2); choose another name\n"
            "SPEC:2:46: links[2].cog[1]: 'ycog2' is chaindyn's name of the y coordinate of the COG of link "
            "2, not so in this chain (it is not the y of links[2].cog); choose another name\n"
            "SPEC:2:56: links[2].cog[3]: 'Ixy2' is chaindyn's name of a product of inertia of link 2, not "
            "so in this chain (inertia: 1 has no Ixy2); choose another name\n"
            "SPEC:2:85: links[3].at[1]: 'Lcog2' is chaindyn's name of the distance of the COG of link 2 "
            "from its joint, not so in this chain (link 2's COG is not Lcog2 along its x axis); choose "
            "another name\n"
            "SPEC:2:92: links[3].at[2]: 'L_03' is chaindyn's name of the length of link 03, not so in this "
            "chain (a link's number has no leading zeros); choose another name"
        ),
    ),
    (  # an index of thousands of digits: no int() of it (Python refuses 4300 digits), and a short message
        "own-spelling-of-thousands-of-digits",
        "name: x\nlinks: [{cog: [L_" + "9" * 5000 + ", 0, 0]}]\n",
        "SPEC:2:16: links[1].cog[1]: 'L_99999999999999999999999999999999999999'... (5002 characters) is "
        "chaindyn's name of the length of link 999999... (5000 digits), not so in this chain (its links are "
        "1..1); choose another name",
    ),
    (  # the document said B(1,1) differs from the published one, of a chain that has no B
        "corrections-one-link-has-no-b",
        'name: x\nlinks: [{}]\nmeta: {corrections: ["B(1,1), note ..."]}\n',
        ("SPEC:3:22: meta.corrections[1]: B(1,1): a chain of one link has no B (no products of two rates)"),
    ),
    (  # each entry within its matrix's shape, G only where it is published
        "corrections-outside-shapes",
        "name: x\nlinks: [{}, {relation: par}]\ngravity: g_y\nmeta:\n  corrections:\n"
        '    - "B(7,9) is wrong"\n    - "M(3,1) too"\n    - "C(1,0) too"\n    - "G_y(3) too"\n'
        '    - "G_x(1): not published"\n',
        (
            "SPEC:6:7: meta.corrections[1]: B(7,9): no entry of B, which is 2 x 1 in this chain\n"
            "SPEC:7:7: meta.corrections[2]: M(3,1): no entry of M, which is 2 x 2 in this chain\n"
            "SPEC:8:7: meta.corrections[3]: C(1,0): no entry of C, which is 2 x 2 in this chain\n"
            "SPEC:9:7: meta.corrections[4]: G_y(3): no entry of G_y, which is 2 x 1 in this chain\n"
            "SPEC:10:7: meta.corrections[5]: G_x(1): G_x is not published (gravity: g_y)"
        ),
    ),
    (  # a note names its entry first; M(1,1) and G_z(2) of gravity: all are entries of two links
        "corrections-no-entry",
        "name: x\nlinks: [{}, {relation: par}]\n"
        'meta: {corrections: ["hello there", "B(1,1)x", "M(1,1) fine", "G_z(2), fine"]}\n',
        (
            "SPEC:3:22: meta.corrections[1]: must start with the entry it corrects, M(i,j), C(i,j), B(i,j) "
            "or G_x(i) as published (B(1,2), ...), got 'hello there'\n"
            "SPEC:3:37: meta.corrections[2]: must start with the entry it corrects, M(i,j), C(i,j), B(i,j) "
            "or G_x(i) as published (B(1,2), ...), got 'B(1,1)x'"
        ),
    ),
]


def _load_error(tmp_path: Path, text: str) -> tuple[str, str]:
    """The message of the error loading text from a file, and the file's path (in a folder named FOLDER)."""
    path = tmp_path / "FOLDER" / "spec.yaml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_spec(path)
    return str(info.value), str(path)


@pytest.mark.parametrize(("case_id", "text", "expected"), CASES, ids=[case[0] for case in CASES])
def test_exact_message(tmp_path: Path, case_id: str, text: str, expected: str) -> None:
    message, path = _load_error(tmp_path, text)
    assert message == expected.replace("SPEC", path)


def test_case_ids_unique() -> None:
    ids = [case[0] for case in CASES]
    assert len(ids) == len(set(ids))


def test_spec_error_is_a_chaindyn_error() -> None:
    """The command line catches ChaindynError and prints one line: spec problems must be inside that family."""
    with pytest.raises(ChaindynError):
        parse_spec("links: []\n", "x.yaml")


def test_parse_spec_uses_source_in_messages() -> None:
    with pytest.raises(SpecError) as info:
        parse_spec("name: x\nlinks: [{}, {}]\n", "<stdin>")
    assert str(info.value) == "<stdin>:2:13: links[2].relation: missing (must be one of par, perp, perpz)"


MANY = """\
name: ../out
title: 3
naem: x
links:
  - {relation: pra, parent: 0, cog: 2}
  - {relaton: par, cog: true}
  - {relation: paralel, parent: 3}
  - {relation: perp, parent: one, cog: .inf}
  - par
  -
cog: half
inertia: 2
gravity: gy
gravity: all
meta: {mfilename: 3, date: x, datetime: 21-Mar-2025 17:33:00}
"""

MANY_EXPECTED = [
    "SPEC:1:7: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got '../out'",
    "SPEC:2:8: title: must be a non-empty string, got 3",
    "SPEC:3:1: naem: unknown key, allowed: name, title, links, cog, inertia, armature, gravity, values, meta (did "
    "you mean 'name'?)",
    "SPEC:5:16: links[1].relation: must be one of par, perp, perpz, got 'pra' (did you mean 'par'?)",
    "SPEC:5:29: links[1].parent: not allowed on link 1 (it sits on the base)",
    "SPEC:5:37: links[1].cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i)"
    + COG_VECTOR
    + ", got 2",
    "SPEC:6:5: links[2].relation: missing (must be one of par, perp, perpz)",
    "SPEC:6:6: links[2].relaton: unknown key, allowed: relation, parent, cog, offset, zero, axis, at (did "
    "you mean 'relation'?)",
    "SPEC:6:25: links[2].cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i)"
    + COG_VECTOR
    + ", got true (a boolean)",
    "SPEC:7:16: links[3].relation: must be one of par, perp, perpz, got 'paralel' (did you mean 'par'?)",
    "SPEC:7:33: links[3].parent: must be an earlier link (1..2), got 3",
    "SPEC:8:30: links[4].parent: must be an integer, an earlier link (1..3), got 'one'",
    "SPEC:8:40: links[4].cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i)"
    + COG_VECTOR
    + ", got .inf",
    "SPEC:9:5: links[5]: must be a mapping with keys relation, parent, cog, offset, zero, axis, at, got 'par'",
    "SPEC:10:4: links[6]: must be a mapping with keys relation, parent, cog, offset, zero, axis, at, "
    "got null (write {} for a link without keys)",
    "SPEC:11:6: cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
    " or vector (xcog_i, ycog_i, zcog_i), got 'half'",
    "SPEC:12:10: inertia: must be 0 (point masses), 1 (diagonal inertia Ixx_i, Iyy_i, Izz_i ab"
    "out the COG) or full (also Ixy_i, Ixz_i, Iyz_i), got 2",
    "SPEC:13:10: gravity: must be one of g_x, g_y, g_z, all, got 'gy' (did you mean 'g_y'?)",
    "SPEC:14:1: gravity: duplicate key (first given at 13:1)",
    "SPEC:15:19: meta.mfilename: must be a string, got 3",
    "SPEC:15:22: meta.date: unknown key, allowed: mfilename, outfilename, datetime, source, joints, corrections (did "
    "you mean 'datetime'?)",
]


def test_all_problems_reported_at_once_in_file_order(tmp_path: Path) -> None:
    """One pass fixes a spec: every problem is in the one error, one line each, sorted by position."""
    message, path = _load_error(tmp_path, MANY)
    assert message.splitlines() == [line.replace("SPEC", path) for line in MANY_EXPECTED]
    assert len(MANY_EXPECTED) == 21


def test_missing_keys_reported_together(tmp_path: Path) -> None:
    message, path = _load_error(tmp_path, "title: t\n")
    assert message == (
        f"{path}:1:1: name: missing (must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..')\n"
        f"{path}:1:1: links: missing (must be a list with one mapping per link, e.g. [{{}}, {{relation: par}}])"
    )


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "absent.yaml"
    with pytest.raises(SpecError) as info:
        load_spec(path)
    assert str(info.value) == f"{path}: cannot read spec file: No such file or directory"


def test_directory_instead_of_file(tmp_path: Path) -> None:
    with pytest.raises(SpecError) as info:
        load_spec(tmp_path)
    assert str(info.value) == f"{tmp_path}: cannot read spec file: Is a directory"


def test_a_loop_of_links(tmp_path: Path) -> None:
    """Two links to each other: named like any unreadable file, not a RuntimeError from resolving it."""
    first, second = tmp_path / "loop1.yaml", tmp_path / "loop2.yaml"
    first.symlink_to(second.name)
    second.symlink_to(first.name)
    with pytest.raises(SpecError) as info:
        load_specs([first])
    assert str(info.value) == f"{first}: cannot read spec file: Too many levels of symbolic links"


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: x\ntitle: \xfcber\nlinks: [{}]\n".encode("latin-1"))
    with pytest.raises(SpecError) as info:
        load_spec(path)
    assert str(info.value) == f"{path}: cannot read spec file: not UTF-8 text (invalid start byte at byte 15)"


def test_duplicate_names_name_both_files(tmp_path: Path) -> None:
    """Two specs with one name would overwrite each other's output files."""
    first, second, third = tmp_path / "a.yaml", tmp_path / "sub" / "b.yaml", tmp_path / "c.yaml"
    second.parent.mkdir()
    first.write_text(GOOD.format(name="same"), encoding="utf-8")
    second.write_text("# a copy\n" + GOOD.format(name="same"), encoding="utf-8")
    third.write_text(GOOD.format(name="other"), encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_specs([first, third, second])
    assert str(info.value) == (
        f"{second}:2:7: name: 'same' is already the name of {first}; names must be unique (they are output file stems)"
    )


def test_a_spec_given_twice_is_named_as_such(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """derive a.yaml ./a.yaml: one file twice, not two specs sharing a name (it clashed with itself)."""
    (tmp_path / "a.yaml").write_text(GOOD.format(name="a"), encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SpecError) as info:
        load_specs(["a.yaml", "./a.yaml"])
    assert str(info.value) == "./a.yaml: the same file as a.yaml, given before (give each spec once)"


def test_load_specs_reports_every_file(tmp_path: Path) -> None:
    """Problems in several files, and a duplicate, all arrive in one error, in the order of the paths."""
    good, bad, dup, absent = (tmp_path / n for n in ("good.yaml", "bad.yaml", "dup.yaml", "absent.yaml"))
    good.write_text(GOOD.format(name="g"), encoding="utf-8")
    bad.write_text("name: b\nlinks: [{}, {relation: paralel}]\n", encoding="utf-8")
    dup.write_text(GOOD.format(name="g"), encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_specs([good, bad, dup, absent])
    assert str(info.value).splitlines() == [
        f"{bad}:2:24: links[2].relation: must be one of par, perp, perpz, got 'paralel' (did you mean 'par'?)",
        f"{dup}:1:7: name: 'g' is already the name of {good}; names must be unique (they are output file stems)",
        f"{absent}: cannot read spec file: No such file or directory",
    ]


def test_find_specs_missing_folder(tmp_path: Path) -> None:
    with pytest.raises(SpecError) as info:
        find_specs(tmp_path / "nowhere")
    assert str(info.value) == f"{tmp_path / 'nowhere'}: spec folder not found"


def test_find_specs_file_instead_of_folder(tmp_path: Path) -> None:
    path = tmp_path / "a.yaml"
    path.write_text(GOOD.format(name="a"), encoding="utf-8")
    with pytest.raises(SpecError) as info:
        find_specs(path)
    assert str(info.value) == f"{path}: not a folder"


def test_find_specs_names_what_it_cannot_read(tmp_path: Path) -> None:
    """A dangling link or a FIFO named like a spec was skipped without a word; the run then left a chain out."""
    (tmp_path / "a.yaml").write_text(GOOD.format(name="a"), encoding="utf-8")
    (tmp_path / "b.yaml").symlink_to(tmp_path / "gone.yaml")
    os.mkfifo(tmp_path / "c.yml")
    with pytest.raises(SpecError) as info:
        find_specs(tmp_path)
    assert str(info.value) == (
        f"{tmp_path / 'b.yaml'}: cannot read: it is a link to nothing\n{tmp_path / 'c.yml'}: cannot read: not a"
        " regular file"
    )


def test_find_specs_leaves_hidden_files_out(tmp_path: Path) -> None:
    """Emacs' lock file of an open arm.yaml is a link to nothing named .#arm.yaml; a hidden folder (.git,
    .backup) holds no specs of the set: neither stops a run nor adds a chain."""
    (tmp_path / "arm.yaml").write_text(GOOD.format(name="arm"), encoding="utf-8")
    (tmp_path / ".#arm.yaml").symlink_to("root@host.1234:1700000000")
    (tmp_path / ".backup").mkdir()
    (tmp_path / ".backup" / "old.yaml").write_text(GOOD.format(name="old"), encoding="utf-8")
    (tmp_path / ".copy.yaml").write_text(GOOD.format(name="copy"), encoding="utf-8")
    assert find_specs(tmp_path) == [tmp_path / "arm.yaml"]


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=200))
def test_arbitrary_text_never_leaks_another_exception(text: str) -> None:
    """No traceback ever reaches the user: any text gives a spec or a SpecError."""
    try:
        assert isinstance(parse_spec(text, "x.yaml"), ChainSpec)
    except SpecError as exc:
        assert str(exc).startswith("x.yaml")


YAMLISH = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-3, 5)
    | st.floats(allow_nan=True)
    | st.sampled_from(["par", "perp", "perpz", "g_y", "all", "x", "a/b", "21-Mar-2025 17:33:00", "2025-03-21"]),
    lambda children: (
        st.lists(children, max_size=4)
        | st.dictionaries(
            st.sampled_from(["name", "title", "links", "cog", "inertia", "gravity", "meta", "relation", "parent", "x"]),
            children,
            max_size=5,
        )
    ),
    max_leaves=12,
)


@settings(max_examples=300, deadline=None)
@given(YAMLISH)
def test_arbitrary_structures_never_leak_another_exception(value: object) -> None:
    """Well-formed YAML of any shape: the loader either accepts it or explains, never crashes."""
    text = yaml.safe_dump(value)
    try:
        parse_spec(text, "x.yaml")
    except SpecError as exc:
        assert all(line.startswith("x.yaml") for line in str(exc).splitlines())


def test_file_too_big_to_be_a_spec(tmp_path: Path) -> None:
    """A 10 MB file is refused before YAML reads it (and its 10 MB line is never printed)."""
    path = tmp_path / "huge.yaml"
    path.write_text("name: " + "x" * (10 << 20) + "\nlinks: [{}]\n", encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_spec(path)
    assert str(info.value) == f"{path}: cannot read spec file: larger than 1 MiB (a spec is a few lines)"


def test_many_bad_links_give_one_line(tmp_path: Path) -> None:
    """Many invalid links (the issue: 1.5 million printed 179 MB): one problem, not one per link."""
    message, path = _load_error(tmp_path, "name: x\nlinks: [" + "bad, " * 1500 + "bad]\n")
    assert message == f"{path}:2:8: links: has 1501 links; a spec may have at most 1000"


def test_aliases_that_repeat_a_spec_to_gigabytes_are_refused() -> None:
    """A 480 kB file of aliases to one long string stands for 8 GB, which the validation and the cache key
    would then hold: refused at once. Anchors as a person uses them (a link repeated) are fine."""
    bomb = (
        'name: x\nlinks: [{}]\nmeta: {corrections: [&b "' + "x" * 400_000 + '", ' + ", ".join(["*b"] * 20_000) + "]}\n"
    )
    with pytest.raises(SpecError) as info:
        parse_spec(bomb, "SPEC")
    message = "SPEC: YAML syntax: anchors and aliases (&a, *a) repeat it to more than 1 MiB; write it out"
    assert str(info.value) == message
    spec = parse_spec("name: x\nlinks: [{}, &l {relation: par}, *l, *l]\n", "SPEC")
    assert [link.relation for link in spec.links] == [None, "par", "par", "par"]
