#pragma once
// Where a sphere's image is centred, as a centroid measures it.
//
// Under perspective a sphere's silhouette is the section of the cone of rays
// tangent to it: an ellipse whose centre is not the projection of the
// sphere's centre but lies further out from the principal point, by the
// centre's normalised offset times r^2 / (z^2 - r^2) (z the depth along the
// optical axis). For the juggling rig's 35 mm balls at 2.7 m that is up to
// 0.04 px, up to 0.13 px for nearer balls at the image's edge; the lens
// distortion moves the centroid of the distorted ellipse by as much again
// (it compresses the outer side). The shift varies slowly with the ball's
// place in the image: a filter averages noise, not this, so the measured
// centroids are corrected for it before triangulation and the updates.

#include <Eigen/Core>
#include <optional>

#include "vigil/stereo/cameras/pinhole_camera.h"

namespace vigil {

/// The pixel centroid of the image of a sphere of radius_m centred at
/// centre_world (perspective and distortion included), or nothing when the
/// sphere is not wholly in front of the camera. radius_m = 0: the centre's
/// projection.
std::optional<Eigen::Vector2d> sphere_image_centroid(const PinholeCamera& camera, const Eigen::Vector3d& centre_world,
                                                     double radius_m);

/// sphere_image_centroid minus the centre's projection: what to subtract from
/// a measured centroid to get the pixel the centre projects to (zero when
/// either is undefined).
Eigen::Vector2d sphere_image_offset_px(const PinholeCamera& camera, const Eigen::Vector3d& centre_world,
                                       double radius_m);

}  // namespace vigil
