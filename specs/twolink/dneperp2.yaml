# Two-link open chain, type perp: joint 2 perpendicular to joint 1, offset by link 1.
name: dneperp2
title: perp
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: perp}  # joint 2 perpendicular to joint 1, offset by link 1
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
