// Everything of hil::dds: transport profiles, QoS presets, the participant factory, typed
// writers/readers, per-run domain ids.
#pragma once

#include "hil/common/dds/domain.hpp"
#include "hil/common/dds/endpoint.hpp"
#include "hil/common/dds/participant.hpp"
#include "hil/common/dds/qos.hpp"
#include "hil/common/dds/transport.hpp"
