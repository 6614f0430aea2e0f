# khep::task: the food-collection mission (state machine, its state units,
# food sensing and sites) on top of khep::control and khep::planning's tour
# optimiser; relocalisation reads the particle cloud's modes and the ray
# table of khep::localisation (hypotheses.hpp).
add_library(khep_task STATIC
  food.cpp
  round_order.cpp
  mission_context.cpp
  estimate_trust.cpp
  explore_state.cpp
  homing_state.cpp
  pick_up_state.cpp
  go_to_food_state.cpp
  drop_off_state.cpp
  relocalise_state.cpp
  unstuck_state.cpp
  mission.cpp)
add_library(khep::task ALIAS khep_task)
target_include_directories(khep_task PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(khep_task PUBLIC cxx_std_17)
target_link_libraries(khep_task
  PUBLIC khep::control khep::planning khep::mapping khep::localisation
  PRIVATE khep::warnings)
