# Three-link unbranched chain, type perpz par (published: header reproduced exactly).
name: dneperzpar3
title: 3 link perpz parallel
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: perpz}  # joint 2 perpendicular to joint 1, along link 1 (axes intersect)
  - {relation: par}  # joint 3 parallel to joint 2
cog: 0
inertia: 0
gravity: all
meta:
  mfilename: mar21perzpar3
  outfilename: dneperzpar3.org
  datetime: 21-Mar-2025 16:03:37
