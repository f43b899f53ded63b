#pragma once
// The whole nn library: layers, initialisers, optimisers, checkpoints.
#include <nn/init.hpp>
#include <nn/mlp.hpp>
#include <nn/optim.hpp>
#include <nn/safetensors.hpp>
