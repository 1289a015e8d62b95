#pragma once
/// Forwarding header: the scene and ray builders now live in the conformance library
/// (accel/conformance/), which `accelbench conformance` uses without the tests being built.
#include "accel/conformance/hard_case_scenes.h"
