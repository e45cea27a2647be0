# Impact validation: single sphere-sphere and sphere-wall impacts through the real engine against
# Hertz theory, rigid-body impulse theory and an independent RK4 integration of the same
# one-contact equations (ReferenceIntegrator.hpp).
poreflow_test(test_normal_impact validation validation/test_normal_impact.cpp)
poreflow_test(test_oblique_impact validation validation/test_oblique_impact.cpp)
