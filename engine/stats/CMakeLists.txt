# The clog statistics of the paper's Sec. 3 (later also the Eq. 2 fit of Fr_m).
add_library(poreflow_stats STATIC ClogStatistics.cpp FroudeFit.cpp PooledClogs.cpp PowerLawTail.cpp RadixSort.cpp)
target_link_libraries(poreflow_stats PUBLIC poreflow_core nlohmann_json::nlohmann_json)
