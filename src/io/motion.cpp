// Motion readers. BVH: the de-facto format of motion capture (Biovision); Pinocchio's
// text format: docs/motion.md.
#include "autorig/io/motion.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/io/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>

namespace autorig {

int MotionClip::find(const std::string& joint_name) const {
    for (std::size_t i = 0; i < joints.size(); ++i)
        if (joints[i].name == joint_name) return int(i);
    return -1;
}

void MotionClip::world_pose(long f, std::vector<Eigen::Quaterniond>& rotation, std::vector<Vec3>& position) const {
    const std::size_t n = joints.size();
    rotation.resize(n);
    position.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
        const Eigen::Quaterniond& r = f < 0 ? joints[j].rest_rotation : rotations[std::size_t(f)][j];
        const Vec3& t = f < 0 ? joints[j].offset : translations[std::size_t(f)][j];
        const int p = joints[j].parent;
        if (p < 0) {
            rotation[j] = r;
            position[j] = t;
        } else {
            rotation[j] = rotation[std::size_t(p)] * r;
            position[j] = position[std::size_t(p)] + rotation[std::size_t(p)] * t;
        }
    }
}

namespace {

std::string stem(const std::string& path) { return std::filesystem::path(path).stem().string(); }

// Splits text into lines (LF or CRLF), keeping 1-based line numbers implicit.
std::vector<std::string_view> split_lines(const std::string& text) {
    std::vector<std::string_view> lines;
    std::size_t start = 0;
    while (start <= text.size()) {
        std::size_t end = text.find('\n', start);
        if (end == std::string::npos) end = text.size();
        std::size_t e = end;
        if (e > start && text[e - 1] == '\r') --e;
        lines.emplace_back(text.data() + start, e - start);
        if (end == text.size()) break;
        start = end + 1;
    }
    return lines;
}

std::vector<std::string_view> split_ws(std::string_view line) {
    std::vector<std::string_view> out;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
        std::size_t j = i;
        while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
        if (j > i) out.push_back(line.substr(i, j - i));
        i = j;
    }
    return out;
}

// A finite number, locale-independent; "+1", "1.", ".5" and exponents accepted.
bool parse_number(std::string_view s, double& v) {
    if (!s.empty() && s[0] == '+') s.remove_prefix(1);
    if (s.empty()) return false;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v);
}

[[noreturn]] void fail(const std::string& path, std::size_t line, const std::string& what) {
    throw InputError(path + ":" + std::to_string(line) + ": " + what);
}

Eigen::Quaterniond axis_angle(const Vec3& v) {
    const double angle = v.norm();
    if (angle < 1e-8) return Eigen::Quaterniond::Identity();
    return Eigen::Quaterniond(Eigen::AngleAxisd(angle, v / angle));
}

// ------------------------------------------------------------------------------- BVH
enum class Channel { Xpos, Ypos, Zpos, Xrot, Yrot, Zrot };

struct BvhJoint {
    std::vector<Channel> channels;
};

class BvhParser {
public:
    BvhParser(const std::string& path, const std::string& text) : path_(path), lines_(split_lines(text)) {
        for (std::size_t l = 0; l < lines_.size() && !in_motion_; ++l) {
            for (auto tok : split_ws(lines_[l])) {
                tokens_.push_back({tok, l + 1});
            }
            // The hierarchy ends at the MOTION keyword; frames are read line by line.
            if (!tokens_.empty() && tokens_.back().text == "MOTION") {
                in_motion_ = true;
                motion_line_ = l + 1;
            }
        }
    }

    MotionClip parse() {
        MotionClip clip;
        clip.source = path_;
        clip.name = stem(path_);
        clip.format = "bvh";
        expect("HIERARCHY");
        const Token root = next();
        if (root.text != "ROOT") fail(path_, root.line, "expected ROOT, found '" + std::string(root.text) + "'");
        parse_joint(clip, -1, false);
        const Token m = next();
        if (m.text != "MOTION")
            fail(path_, m.line, "expected MOTION after the hierarchy, found '" + std::string(m.text) + "'");
        parse_motion(clip);
        return clip;
    }

private:
    struct Token {
        std::string_view text;
        std::size_t line;
    };
    const std::string& path_;
    std::vector<std::string_view> lines_;
    std::vector<Token> tokens_;
    std::size_t pos_ = 0;
    bool in_motion_ = false;
    std::size_t motion_line_ = 0;
    std::vector<BvhJoint> bvh_;
    static constexpr int kMaxDepth = 1000;
    int depth_ = 0;

    Token next() {
        if (pos_ >= tokens_.size())
            fail(path_, tokens_.empty() ? 1 : tokens_.back().line, "unexpected end of the hierarchy");
        return tokens_[pos_++];
    }
    void expect(std::string_view word) {
        const Token t = next();
        if (t.text != word)
            fail(path_, t.line, "expected " + std::string(word) + ", found '" + std::string(t.text) + "'");
    }
    double number() {
        const Token t = next();
        double v;
        if (!parse_number(t.text, v)) fail(path_, t.line, "'" + std::string(t.text) + "' is not a finite number");
        return v;
    }

    void parse_joint(MotionClip& clip, int parent, bool end_site) {
        // The hierarchy is parsed recursively: bound the nesting so a hostile file
        // cannot exhaust the stack (real skeletons nest a few dozen levels).
        if (++depth_ > kMaxDepth)
            fail(path_, pos_ < tokens_.size() ? tokens_[pos_].line : 0,
                 "hierarchy nested more than " + std::to_string(kMaxDepth) + " levels deep");
        MotionJoint j;
        j.parent = parent;
        j.end_site = end_site;
        const std::size_t name_line = pos_ < tokens_.size() ? tokens_[pos_].line : 0;
        if (end_site) {
            expect("Site");
            j.name = clip.joints[std::size_t(parent)].name + "_End";
        } else {
            // Names may contain spaces in some exporters; take everything up to "{" on the line.
            std::string name;
            while (pos_ < tokens_.size() && tokens_[pos_].text != "{" && tokens_[pos_].line == name_line) {
                if (!name.empty()) name += ' ';
                name += std::string(tokens_[pos_++].text);
            }
            if (name.empty()) fail(path_, name_line, "joint without a name");
            j.name = name;
        }
        expect("{");
        expect("OFFSET");
        j.offset.x() = number();
        j.offset.y() = number();
        j.offset.z() = number();
        BvhJoint b;
        if (!end_site) {
            const Token c = next();
            if (c.text != "CHANNELS") fail(path_, c.line, "expected CHANNELS, found '" + std::string(c.text) + "'");
            const Token nt = next();
            double nd;
            if (!parse_number(nt.text, nd) || nd != std::floor(nd) || nd < 0 || nd > 6)
                fail(path_, nt.line, "CHANNELS count must be 0 to 6, found '" + std::string(nt.text) + "'");
            for (int i = 0; i < int(nd); ++i) {
                const Token ch = next();
                static const std::pair<const char*, Channel> names[] = {
                    {"Xposition", Channel::Xpos}, {"Yposition", Channel::Ypos}, {"Zposition", Channel::Zpos},
                    {"Xrotation", Channel::Xrot}, {"Yrotation", Channel::Yrot}, {"Zrotation", Channel::Zrot}};
                bool found = false;
                for (const auto& [n, kind] : names)
                    if (ch.text == n) {
                        b.channels.push_back(kind);
                        found = true;
                    }
                if (!found) fail(path_, ch.line, "unknown channel '" + std::string(ch.text) + "'");
            }
        }
        const int self = int(clip.joints.size());
        for (const auto& other : clip.joints)
            if (other.name == j.name && !end_site) fail(path_, name_line, "duplicate joint name '" + j.name + "'");
        clip.joints.push_back(j);
        bvh_.push_back(b);
        while (true) {
            const Token t = next();
            if (t.text == "}") break;
            if (t.text == "JOINT") {
                if (end_site) fail(path_, t.line, "End Site cannot have children");
                parse_joint(clip, self, false);
            } else if (t.text == "End") {
                if (end_site) fail(path_, t.line, "End Site cannot have children");
                parse_joint(clip, self, true);
            } else {
                fail(path_, t.line, "expected JOINT, End Site or }, found '" + std::string(t.text) + "'");
            }
        }
        --depth_;
    }

    void parse_motion(MotionClip& clip) {
        std::size_t nchannels = 0;
        for (const auto& b : bvh_) nchannels += b.channels.size();
        std::size_t l = motion_line_; // 0-based index of the line after MOTION
        auto next_line = [&]() -> std::vector<std::string_view> {
            while (l < lines_.size()) {
                auto t = split_ws(lines_[l++]);
                if (!t.empty()) return t;
            }
            fail(path_, lines_.size(), "unexpected end of file in the MOTION header");
        };
        auto t = next_line();
        if (t.size() != 2 || t[0] != "Frames:") fail(path_, l, "expected 'Frames: N'");
        double nf;
        if (!parse_number(t[1], nf) || nf != std::floor(nf) || nf < 1)
            fail(path_, l, "bad frame count '" + std::string(t[1]) + "'");
        t = next_line();
        if (t.size() != 3 || t[0] != "Frame" || t[1] != "Time:") fail(path_, l, "expected 'Frame Time: SECONDS'");
        // A microsecond to an hour: outside it the clip's times (and a player's frame rate)
        // are not numbers a glTF animation can carry.
        if (!parse_number(t[2], clip.frame_time) || !(clip.frame_time >= 1e-6 && clip.frame_time <= 3600))
            fail(path_, l, "bad frame time '" + std::string(t[2]) + "' (expected seconds between 1e-6 and 3600)");
        const std::size_t frames = std::size_t(nf);
        // The declared count is untrusted: reserve no more than the lines that are left.
        clip.rotations.reserve(std::min(frames, lines_.size() - std::min(l, lines_.size())));
        clip.translations.reserve(clip.rotations.capacity());
        std::vector<double> values(nchannels);
        for (; l < lines_.size(); ++l) {
            const auto toks = split_ws(lines_[l]);
            if (toks.empty()) continue;
            if (clip.rotations.size() == frames)
                fail(path_, l + 1, "more frames than the " + std::to_string(frames) + " declared");
            if (toks.size() != nchannels)
                fail(path_, l + 1,
                     "frame has " + std::to_string(toks.size()) + " values, the hierarchy has " +
                         std::to_string(nchannels) + " channels");
            for (std::size_t i = 0; i < nchannels; ++i) {
                if (!parse_number(toks[i], values[i]))
                    fail(path_, l + 1, "'" + std::string(toks[i]) + "' is not a finite number");
                // Far beyond any capture's positions or angles; past it, poses overflow.
                if (std::abs(values[i]) > 1e9)
                    fail(path_, l + 1, "value '" + std::string(toks[i]) + "' is out of range (at most 1e9)");
            }
            std::vector<Eigen::Quaterniond> rot(clip.joints.size(), Eigen::Quaterniond::Identity());
            std::vector<Vec3> tr(clip.joints.size());
            std::size_t k = 0;
            for (std::size_t j = 0; j < clip.joints.size(); ++j) {
                Vec3 t3 = clip.joints[j].offset;
                Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
                for (Channel c : bvh_[j].channels) {
                    const double v = values[k++];
                    const double a = v * M_PI / 180.0;
                    switch (c) {
                    case Channel::Xpos:
                        t3.x() = v;
                        break;
                    case Channel::Ypos:
                        t3.y() = v;
                        break;
                    case Channel::Zpos:
                        t3.z() = v;
                        break;
                    // Rotations compose in the listed order: R = R_first * R_second * R_third.
                    case Channel::Xrot:
                        q = q * Eigen::Quaterniond(Eigen::AngleAxisd(a, Vec3::UnitX()));
                        break;
                    case Channel::Yrot:
                        q = q * Eigen::Quaterniond(Eigen::AngleAxisd(a, Vec3::UnitY()));
                        break;
                    case Channel::Zrot:
                        q = q * Eigen::Quaterniond(Eigen::AngleAxisd(a, Vec3::UnitZ()));
                        break;
                    }
                }
                rot[j] = q.normalized();
                tr[j] = t3;
            }
            clip.rotations.push_back(std::move(rot));
            clip.translations.push_back(std::move(tr));
        }
        if (clip.rotations.size() != frames)
            fail(path_, lines_.size(),
                 std::to_string(frames) + " frames declared, " + std::to_string(clip.rotations.size()) + " found");
    }
};

// ------------------------------------------------------------------------- Pinocchio
constexpr int kPinJoints = 19;
constexpr int kPinParents[kPinJoints] = {-1, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 9, 11, 12, 13, 9, 15, 16, 17};
// Chains 1-4 and 11-14 lie on the capture's +y, which becomes +x after the axis
// permutation: the character's left when it faces +z (toes point along +z).
const char* const kPinNames[kPinJoints] = {
    "Hips",      "LeftUpLeg",     "LeftLeg",  "LeftFoot",     "LeftToe_End",  "RightUpLeg", "RightLeg",
    "RightFoot", "RightToe_End",  "Spine",    "Head",         "LeftShoulder", "LeftArm",    "LeftForeArm",
    "LeftHand",  "RightShoulder", "RightArm", "RightForeArm", "RightHand"};
const bool kPinEnd[kPinJoints] = {false, false, false, false, true, false, false, false, true, false,
                                  true,  false, false, false, true, false, false, false, true};

// The reference pose of Pinocchio's motions/reference-pose.txt (the root's
// rotation zeroed, as the demo does): 19 x (axis-angle, translation).
const double kPinReference[kPinJoints * 6] = {
    0.0,
    0.0,
    0.0,
    -239.747966657787,
    528.8079085296968,
    824.003250634485,
    0.0,
    0.07421882822297582,
    -0.0,
    0.0,
    101.7259979248047,
    0.0,
    0.0,
    0.2250166493605267,
    0.0,
    0.0,
    0.0,
    -390.8139953613281,
    -0.0,
    0.2742693567580709,
    -0.0,
    0.0,
    0.0,
    -380.1099853515625,
    0.0,
    -0.0,
    0.0,
    167.8670043945313,
    0.0,
    0.0,
    0.0,
    0.07421882822297582,
    -0.0,
    0.0,
    -101.7259979248047,
    0.0,
    0.0,
    0.2250166493605267,
    0.0,
    0.0,
    0.0,
    -390.8139953613281,
    -0.0,
    0.2742693567580709,
    -0.0,
    0.0,
    0.0,
    -380.1099853515625,
    0.0,
    -0.0,
    0.0,
    167.8670043945313,
    0.0,
    0.0,
    -0.0,
    0.2114189413041665,
    0.0,
    -50.0,
    0.0,
    96.2499008178711,
    0.04333145867808721,
    0.001625053310422895,
    -0.1178766858603095,
    0.0,
    0.0,
    479.9630126953125,
    -0.2432491860025614,
    -0.01646272902648508,
    -0.1357890434708229,
    0.0,
    0.0,
    426.9849853515625,
    0.4110673301167482,
    -0.07179547997442083,
    0.223251015556675,
    0.0,
    176.7760009765625,
    2.123519897460938,
    0.05564195976910109,
    -0.1970120842592028,
    -0.5503636706436617,
    0.0,
    0.0,
    -263.0299987792969,
    0.01854052737835739,
    -0.05639195309438585,
    -0.0005072173454329611,
    0.0,
    0.0,
    -224.7669982910156,
    0.2432491860025614,
    0.01646272902648508,
    0.1357890434708229,
    0.0,
    0.0,
    426.9849853515625,
    -0.4110673301167482,
    0.07179547997442083,
    0.223251015556675,
    0.0,
    -176.7760009765625,
    2.123519897460938,
    0.05564195976910109,
    -0.1970120842592028,
    -0.5503636706436617,
    0.0,
    0.0,
    -263.0299987792969,
    0.01854052737835739,
    -0.05639195309438585,
    -0.0005072173454329611,
    0.0,
    0.0,
    -224.7669982910156,
};

// Capture frame (Z up) -> Y up: (x, y, z) -> (y, z, x), the rotation by 4pi/3 about (1,1,1).
Eigen::Matrix3d pinocchio_axes() {
    Eigen::Matrix3d C;
    C << 0, 1, 0, 0, 0, 1, 1, 0, 0;
    return C;
}

void pinocchio_joint(const double* six, Eigen::Quaterniond& r, Vec3& t) {
    static const Eigen::Matrix3d C = pinocchio_axes();
    const Vec3 aa(six[0], six[1], six[2]);
    // Conjugating by C turns a rotation about capture axis a into one about C a.
    r = axis_angle(C * aa);
    t = C * Vec3(six[3], six[4], six[5]);
}

} // namespace

namespace {

constexpr std::size_t kMaxMotionBytes = std::size_t(1) << 30;

std::size_t bom_length(const std::string& text) {
    return text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
}

MotionClip bvh_from_text(const std::string& path, std::string text) {
    text.erase(0, bom_length(text));
    BvhParser parser(path, text);
    return parser.parse();
}

MotionClip pinocchio_from_text(const std::string& path, const std::string& text) {
    MotionClip clip;
    clip.source = path;
    clip.name = stem(path);
    clip.format = "pinocchio";
    clip.frame_time = 1.0 / 120.0;
    for (int k = 0; k < kPinJoints; ++k) {
        MotionJoint j;
        j.name = kPinNames[k];
        j.parent = kPinParents[k];
        j.end_site = kPinEnd[k];
        pinocchio_joint(&kPinReference[k * 6], j.rest_rotation, j.offset);
        clip.joints.push_back(j);
    }
    const auto lines = split_lines(text);
    double values[kPinJoints * 6];
    for (std::size_t l = 0; l < lines.size(); ++l) {
        const auto toks = split_ws(lines[l]);
        if (toks.empty() || toks[0][0] == '#') continue;
        if (toks.size() != kPinJoints * 6)
            fail(path, l + 1, "frame has " + std::to_string(toks.size()) + " numbers, Pinocchio's format needs 114");
        for (std::size_t i = 0; i < toks.size(); ++i)
            if (!parse_number(toks[i], values[i]))
                fail(path, l + 1, "'" + std::string(toks[i]) + "' is not a finite number");
        std::vector<Eigen::Quaterniond> rot(kPinJoints);
        std::vector<Vec3> tr(kPinJoints);
        for (int k = 0; k < kPinJoints; ++k) pinocchio_joint(&values[k * 6], rot[std::size_t(k)], tr[std::size_t(k)]);
        clip.rotations.push_back(std::move(rot));
        clip.translations.push_back(std::move(tr));
    }
    if (clip.rotations.empty()) throw InputError(path + ": no frames (expected lines of 114 numbers)");
    return clip;
}

} // namespace

MotionClip load_bvh(const std::string& path) { return bvh_from_text(path, read_file(path, kMaxMotionBytes)); }

MotionClip load_pinocchio_motion(const std::string& path) {
    return pinocchio_from_text(path, read_file(path, kMaxMotionBytes));
}

MotionClip load_motion(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    // A mesh given as the motion (an easy slip on a command line full of file names) is said
    // to be one, before its lines could be read as a Pinocchio motion's.
    const auto& meshes = mesh_extensions();
    if (ext.size() > 1 && std::find(meshes.begin(), meshes.end(), ext.substr(1)) != meshes.end())
        throw InputError(path +
                         ": a mesh file, not a motion file (motions are BVH .bvh or Pinocchio's motion text .txt)");
    const std::string head = read_file(path, kMaxMotionBytes);
    std::size_t i = bom_length(head);
    while (i < head.size() && std::isspace(static_cast<unsigned char>(head[i]))) ++i;
    if (head.compare(i, 9, "HIERARCHY") == 0) return bvh_from_text(path, head);
    // Pinocchio's format: a .txt file, or text starting with a number or a comment.
    if (ext == ".txt" || (i < head.size() && (std::isdigit(static_cast<unsigned char>(head[i])) || head[i] == '-' ||
                                              head[i] == '+' || head[i] == '.' || head[i] == '#')))
        return pinocchio_from_text(path, head);
    throw InputError(path + ": not a motion file (motions are BVH .bvh or Pinocchio's motion text .txt)");
}

} // namespace autorig
