# Three-link unbranched chain, type perp par (published: header reproduced exactly).
name: dneperppar3
title: perp par
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: perp}  # joint 2 perpendicular to joint 1, offset by link 1
  - {relation: par}  # joint 3 parallel to joint 2
cog: 0
inertia: 0
gravity: all
meta:
  mfilename: mar21perppar3
  outfilename: dneperppar3.org
  datetime: 21-Mar-2025 17:33:00
