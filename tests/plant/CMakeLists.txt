# Unit tests of the simulated vehicle (sim_host plant and environment): equilibrium, closed-form free fall and drag,
# rotor efficiency, where disturbances enter, the efficiency schedule. No controller in the loop.
funnelfc_add_gtest(test_plant SOURCES test_plant.cpp LIBS funnelfc_sim LABELS unit)
