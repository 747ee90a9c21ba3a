# Three-link unbranched chain, type par par (published: header reproduced exactly).
name: dneplanar3
title: planar 3 link parallel
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: par}  # joint 2 parallel to joint 1
  - {relation: par}  # joint 3 parallel to joint 2
cog: 0
inertia: 0
gravity: all
meta:
  mfilename: mar21parpar3
  outfilename: dneplanar3a.org
  datetime: 21-Mar-2025 17:22:59
