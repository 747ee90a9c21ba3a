"""A two-link document in the published layout, as small as one can be: the parser tests' starting point
(test_published, and test_reference, which skips where the published documents are absent)."""

# line 5 is M(1,1), 6 M(2,1), 7 M(1,2), 8 M(2,2) (column-major); a_1 is defined on line 12
SMALL = """% nlinks=2
\\[M=
\\begin{bmatrix} x & y\\\\ z & w \\end{bmatrix}
\\]
% a_1 + m_2
% 0
% L_1^2*m_2
% cos(theta_2)
where
\\[a_1=
m_1
\\]
% m_1
"""
