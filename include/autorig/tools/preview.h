#pragma once
// Pictures of a rig on the CPU (no display, no GPU): the mesh shaded with a z-buffer,
// the skeleton drawn over it, optionally coloured by weights and bent into a test
// pose so that bad weights show. See docs/preview.md.
#include "autorig/core/rig.h"
#include <cstdint>
#include <string>
#include <vector>

namespace autorig {

/// Orthographic views in canonical space (+Y up, character faces +Z, its left at +X).
/// The most pixels a preview renders, all views together (one 8192-pixel square tile).
constexpr long long kMaxPreviewPixels = 8192LL * 8192LL;

enum class PreviewView {
    Front, ///< camera on +Z looking toward -Z (at the face): image right = +X, up = +Y
    Side,  ///< camera on +X (the character's left) looking toward -X: image right = -Z, up = +Y
    Top    ///< camera on +Y looking down: image right = +X, image up = -Z
};
enum class PreviewPose {
    Rest, ///< the bind pose as stored
    Test  ///< fixed bends of arms, elbows, legs, knees and spine, skinned with the rig's weights
};

/// "front" / "side" / "top" (case-insensitive), InputError otherwise.
PreviewView parse_preview_view(const std::string& s);
const char* to_string(PreviewView v);
/// Comma-separated list of views, e.g. "front,side,top". InputError for an unknown one or an empty list.
std::vector<PreviewView> parse_preview_views(const std::string& s);

struct PreviewOptions {
    std::vector<PreviewView> views{PreviewView::Front}; ///< tiled left to right, one square tile each
    int size = 512;                                     ///< tile side in pixels, 16..8192
    /// "" = plain grey surface, "all" = each vertex coloured by its dominant joint,
    /// otherwise a joint name: heat map of that joint's weight (vertices without weight
    /// for it stay grey).
    std::string weights;
    PreviewPose pose = PreviewPose::Rest;
    bool skeleton = true; ///< draw bones (lines) and joints (dots) over the mesh
    double margin = 0.06; ///< empty border around the mesh, as a fraction of the tile
    int threads = 0;      ///< for parallel_for; the image does not depend on it
};

/// How one tile maps canonical space to pixels. Pixel (x, y) has its centre at
/// (x + 0.5, y + 0.5); x grows to the right, y downwards; whole image coordinates.
struct PreviewViewport {
    PreviewView view = PreviewView::Front;
    int x0 = 0, y0 = 0, size = 0;                             ///< tile origin and side in the image
    Vec3 right{1, 0, 0}, up{0, 1, 0}, toward_camera{0, 0, 1}; ///< canonical axes of the tile
    Vec3 center{0, 0, 0};                                     ///< canonical point shown at the tile's centre
    double pixels_per_unit = 1;
    /// Image coordinates (x, y) and depth (larger = nearer the camera) of a canonical point.
    Vec3 project(const Vec3& canonical) const;
    /// Pixel positions of the skeleton's joints (posed), #joints entries, image coordinates.
    std::vector<Eigen::Vector2d> joints;
};

/// RGBA8 pixels plus what tests and tools need to check the picture.
struct Image {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgba;         ///< width*height*4, rows top to bottom
    std::vector<std::uint8_t> mask;         ///< width*height, 1 where the mesh covers the pixel centre
    std::vector<int> face;                  ///< width*height, visible triangle index or -1
    std::vector<PreviewViewport> viewports; ///< one per view, in options.views order
};

/// Vertex positions as drawn: rig.mesh.V rotated into canonical space and, for
/// PreviewPose::Test, skinned into the test pose.  P  #V by 3.
Points preview_positions(const Rig& rig, PreviewPose pose);
/// Joint positions as drawn (canonical, posed), #joints by 3.
Points preview_joint_positions(const Rig& rig, PreviewPose pose);

/// Per-vertex surface colour (linear 0..1 RGB before shading), #V by 3, for
/// options.weights. For a joint name, a vertex is grey (r = g = b) exactly when its
/// weight for that joint is 0 and a saturated heat colour (blue -> red) otherwise.
/// Throws InputError for an unknown joint name.
Eigen::MatrixXf preview_vertex_colors(const Rig& rig, const PreviewOptions& options);

/// Renders the rig. Preconditions: rig.weights is #V by #joints (may be empty when
/// options.weights is "" and the pose is Rest). Throws InputError for bad options
/// (size, unknown joint, no views) and RigError for a rig without vertices.
Image render_preview(const Rig& rig, const PreviewOptions& options = {});

/// PNG bytes of the image (RGBA, stb_image_write).
std::string encode_png(const Image& image);
/// Writes encode_png(image) atomically; OutputError on failure.
void save_png(const std::string& path, const Image& image);
/// JPEG bytes of the image (baseline, alpha dropped; stb_image_write), quality 1..100.
std::string encode_jpeg(const Image& image, int quality = 90);

enum class ImageFormat { Png, Jpeg };
/// The format a picture's path names by its extension: .png, or .jpg/.jpeg (any case).
/// InputError naming the path for any other, so a preview is refused before it is rendered.
ImageFormat image_format_of(const std::string& path);
/// Writes the image atomically in the format its path names (image_format_of).
void save_image(const std::string& path, const Image& image);
/// render_preview + save_image: what `autorig rig --preview OUT.png` calls.
void write_preview(const Rig& rig, const std::string& path, const PreviewOptions& options = {});

} // namespace autorig
