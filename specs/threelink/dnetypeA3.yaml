# Three-link branched chain, joints 2 and 3 both on link 1, type par par
# (published: planar, link 1's COG at its end, only G_y).
name: dnetypeA3
title: 3 link planar branched
links:
  - {cog: 1}  # joint 1 turns about the base z axis; COG at the end of link 1
  - {parent: 1, relation: par}  # joint 2 parallel to joint 1; on link 1
  - {parent: 1, relation: par}  # joint 3 parallel to joint 1; also on link 1
cog: 0
inertia: 0
gravity: g_y
meta:
  datetime: 07-Mar-2025 17:16:37
