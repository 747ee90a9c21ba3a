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
  # Where the published document is wrong (checked against it by tests/test_corrections.py):
  corrections:
    - 'B(1,1), the coefficient of $\dot{\theta}_1\dot{\theta}_2$ in $\tau_1$ (repeated as B1 and t_1 in the published document): the published entry has stray half-size terms and a term $L_1\,L_{cog3}\,m_3\,s_3$; the right value is $-2\,C(2,1)$.'
    - 'B(1,2), the coefficient of $\dot{\theta}_1\dot{\theta}_3$ in $\tau_1$ (repeated as B2): the published entry has $c_3\,s_2$ where $s_{23}$ belongs; the right value is $-2\,L_{cog3}\,m_3\,s_{23}\,(L_1 + L_{cog3}\,c_{23} + L_2\,c_2)$.'
