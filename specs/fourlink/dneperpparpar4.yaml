# Four-link unbranched chain, type perp par par.
name: dneperpparpar4
title: perp par par
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: perp}  # joint 2 perpendicular to joint 1, offset by link 1
  - {relation: par}  # joint 3 parallel to joint 2
  - {relation: par}  # joint 4 parallel to joint 3
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
