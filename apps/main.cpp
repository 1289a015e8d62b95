#include "accel/api/registry.h"
#include <iostream>
int main() { for (auto* e : accelbench::Registry::instance().entries()) std::cout << e->name << "\n"; }
