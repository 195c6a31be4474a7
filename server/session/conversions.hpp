#pragma once
#include "powderdem/simulation.hpp"
#include "powderdem/v1/service.pb.h"

namespace powderdem::server {

v1::Diagnostics to_proto(const Diagnostics& diagnostics);

}  // namespace powderdem::server
