# Four-link unbranched chain, type perp perp perp.
name: dneperpperpperp4
title: perp perp perp
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: perp}  # joint 2 perpendicular to joint 1, offset by link 1
  - {relation: perp}  # joint 3 perpendicular to joint 2, offset by link 2
  - {relation: perp}  # joint 4 perpendicular to joint 3, offset by link 3
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
