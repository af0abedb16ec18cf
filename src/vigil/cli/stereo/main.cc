// vigil-stereo: the juggling sensor's commands (stereo, stereo-eval, sim
// juggle). `vigil` hands these to this binary, so that only they load OpenCV
// and GStreamer; it can also be run by itself.
#include "vigil/cli/command_registry.h"

int main(int argc, char** argv) {
  return vigil::cli::run_commands(argc, argv, "vigil-stereo: the juggling sensor (raw images in, 1 kHz ball states out)");
}
