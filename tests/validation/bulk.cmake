# Bulk physics validation: one sphere rolling on a floor against the closed forms of the
# constant-torque rolling model, and a poured bed's packing fraction.
poreflow_test(test_rolling validation validation/test_rolling.cpp)
# The same sliding, spin-up and rolling on a strut of the frame, with the strut's Hertz radius.
poreflow_test(test_frame_rolling validation validation/test_frame_rolling.cpp)
poreflow_test(test_packing validation validation/test_packing.cpp)
# The packing fraction over 4 seeds with and without rolling resistance (opt-in: long).
poreflow_test(test_packing_long long validation/test_packing_long.cpp)
poreflow_test(test_frame_flow validation validation/test_frame_flow.cpp)
target_link_libraries(test_frame_flow PRIVATE poreflow_frame)
