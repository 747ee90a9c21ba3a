# Two-link open chain, type par: joint 2 parallel to joint 1.
name: dnepar2
title: par
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: par}  # joint 2 parallel to joint 1
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
