# Impact validation: single sphere-sphere and sphere-wall impacts through the real engine against
# Hertz theory, rigid-body impulse theory and an independent RK4 integration of the same
# one-contact equations (ReferenceIntegrator.hpp).
poreflow_test(test_normal_impact validation validation/test_normal_impact.cpp)
poreflow_test(test_oblique_impact validation validation/test_oblique_impact.cpp)
# The tangential and rolling parts of the sphere-sphere contact: the other sphere's lever, the
# friction torque on both, the pair's rolling torque with the reduced radius.
poreflow_test(test_pair_contact validation validation/test_pair_contact.cpp)
