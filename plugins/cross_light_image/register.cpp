// The slvnav_cross_light_image plugin library: its one manifest.
#include <slvnav/register.hpp>
#include <slvnav_cross_light_image/image_folder.hpp>
#include <slvnav_cross_light_image/nodes.hpp>

using slvnav::make_entry;
using namespace slvnav::cross_light_image;

SLVNAV_PLUGIN_LIBRARY(
    "slvnav_cross_light_image", "1.0.0",
    make_entry<CrossLightRendererNode>("cross_light_renderer",
                                       "synthetic downward camera images of the grid and the laser cross: truth -> images")
        .with_params(kRendererParams.items)
        .with_inputs(kRendererInputs)
        .with_outputs(kRendererOutputs),
    make_entry<CrossLightDetectorNode>("cross_light_detector",
                                       "paper Section 5: Canny + Hough lines -> laser cross, segment, node pixels")
        .with_params(kDetectorParams.items)
        .with_inputs(kDetectorInputs)
        .with_outputs(kDetectorOutputs),
    make_entry<ImageFolderSource>("image_folder",
                                  "recorded camera images (EuRoC cam0 folder or a timestamps file, PNG) -> images")
        .with_params(kImageFolderParams)
        .with_outputs(kImageFolderOutputs))
