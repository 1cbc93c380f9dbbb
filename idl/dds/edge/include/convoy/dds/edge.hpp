#pragma once
// The thin typed DDS edge of convoy: Participant, Writer<T>, Reader<T>, WaitForMatched.
#include "convoy/dds/domain_claim.hpp"     // IWYU pragma: export
#include "convoy/dds/participant.hpp"      // IWYU pragma: export
#include "convoy/dds/reader.hpp"           // IWYU pragma: export
#include "convoy/dds/return_code.hpp"      // IWYU pragma: export
#include "convoy/dds/robot_id_filter.hpp"  // IWYU pragma: export
#include "convoy/dds/topics.hpp"           // IWYU pragma: export
#include "convoy/dds/traits.hpp"           // IWYU pragma: export
#include "convoy/dds/wait.hpp"             // IWYU pragma: export
#include "convoy/dds/writer.hpp"           // IWYU pragma: export
