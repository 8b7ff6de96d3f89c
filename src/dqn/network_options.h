// The Q-network a run config describes, as QNetworkOptions (LibTorch; the sizes alone, without
// LibTorch, are in dqn/resources.h).
#pragma once

#include <cstdint>

#include "dqn/config.h"
#include "envs/env.h"
#include "nets/q_network.h"

namespace chdqn {

// The options of the config's network for a population of K members.
QNetworkOptions network_options(const RunConfig& config, const EnvSpec& spec, int64_t population);

// Trainable parameters per member, counted on the built module (tests check that it equals
// dqn/resources.h's network_parameters).
int64_t count_network_parameters(const RunConfig& config);

}  // namespace chdqn
