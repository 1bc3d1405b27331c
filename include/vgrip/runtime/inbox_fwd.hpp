// Declarations only, for the headers of nodes that hold their inputs' inboxes: the message types and
// the Inbox template, so that such a header needs neither the generated LCM headers nor inbox.hpp (its
// source file includes them).
#pragma once

namespace vgrip {
class arm_command_t;
class arm_status_t;
class conveyor_t;
class features_t;
class stereo_image_t;
}  // namespace vgrip

namespace vgrip::runtime {
template <class T>
class Inbox;
}  // namespace vgrip::runtime
