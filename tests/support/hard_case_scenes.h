#pragma once
/// Forwarding header: the scene and ray builders now live in the conformance library
/// (tests/conformance/), which `accelbench conformance` uses without the tests being built.
#include "tests/conformance/hard_case_scenes.h"
