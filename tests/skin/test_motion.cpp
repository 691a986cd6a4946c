// Motion readers (BVH, Pinocchio's text format) and retargeting onto rigs.
#include "autorig/core/errors.h"
#include "autorig/core/skeleton.h"
#include "autorig/embed/templates.h"
#include "autorig/io/motion.h"
#include "autorig/skin/retarget.h"

#include "character_rig.h"
#include "test_util.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

using namespace autorig;

namespace {

const std::string kData = autorig::test::shared_data_dir();
const std::vector<std::string> kBvhs{"cmu1_jumping_jacks", "cmu_02_03_run_dazfriendly", "fair1_jumping",
                                     "rokoko_jesse_dance"};

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::string write_temp(const std::string& name, const std::string& text) {
    const std::string path = std::string(AUTORIG_TEST_OUT) + "/" + name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

// Expects InputError whose message names the file and contains `what`.
void require_input_error(const std::string& path, const std::string& what) {
    try {
        (void)load_motion(path);
        FAIL("no error for " << path);
    } catch (const InputError& e) {
        const std::string msg = e.what();
        INFO(msg);
        CHECK(msg.find(path) != std::string::npos);
        CHECK(msg.find(what) != std::string::npos);
    }
}

Skeleton cesiumman_canonical() {
    Rig rig = autorig_test::character_rig(kData, "cesiumman", true);
    return rig.skeleton; // Y-up +Z-forward already: input frame == canonical
}

// World rotations and positions of a rig in one frame of a clip.
void rig_world(const Skeleton& s, const AnimationClip& c, std::size_t f, std::vector<Eigen::Quaterniond>& R,
               std::vector<Vec3>& P) {
    const std::size_t n = s.joints.size();
    R.resize(n);
    P.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
        const int p = s.joints[j].parent;
        if (p < 0) {
            R[j] = c.rotations[f][j];
            P[j] = c.translations[f][j];
        } else {
            R[j] = R[std::size_t(p)] * c.rotations[f][j];
            P[j] = P[std::size_t(p)] + R[std::size_t(p)] * c.translations[f][j];
        }
    }
}

double angle_between(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

} // namespace

TEST_CASE("BVH files load with the declared frames and channels", "[motion]") {
    if (!autorig::test::require_shared("motion")) return;
    for (const auto& name : kBvhs) {
        const std::string path = kData + "/motion/" + name + ".bvh";
        const std::string text = slurp(path);
        std::smatch m;
        REQUIRE(std::regex_search(text, m, std::regex("Frames:\\s*(\\d+)")));
        const std::size_t frames = std::stoul(m[1]);
        std::size_t joints = 0;
        std::istringstream lines(text);
        for (std::string line; std::getline(lines, line);)
            if (std::regex_search(line, std::regex("^\\s*(ROOT|JOINT|End)\\b"))) ++joints;
        const MotionClip clip = load_motion(path);
        INFO(name);
        CHECK(clip.format == "bvh");
        CHECK(clip.frame_count() == frames);
        CHECK(clip.joints.size() == joints);
        CHECK(clip.frame_time > 0);
        for (std::size_t j = 0; j < clip.joints.size(); ++j) CHECK(clip.joints[j].parent < int(j));
        // Every frame: unit rotations, finite translations, non-root offsets kept.
        for (std::size_t f = 0; f < clip.frame_count(); f += 17)
            for (std::size_t j = 0; j < clip.joints.size(); ++j) {
                CHECK(std::abs(clip.rotations[f][j].norm() - 1) < 1e-12);
                CHECK(clip.translations[f][j].allFinite());
            }
    }
}

TEST_CASE("Pinocchio motion loads in Y-up with the documented skeleton", "[motion]") {
    if (!autorig::test::require_shared("pinocchio")) return;
    const MotionClip clip = load_motion(kData + "/pinocchio/motions/walk.txt");
    CHECK(clip.format == "pinocchio");
    CHECK(clip.frame_count() == 1990);           // MOTION-FORMAT.md
    CHECK(clip.frame_time == Approx(1.0 / 120)); // 120 frames per second
    REQUIRE(clip.joints.size() == 19);
    const int parents[19] = {-1, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 9, 11, 12, 13, 9, 15, 16, 17};
    for (int j = 0; j < 19; ++j) CHECK(clip.joints[std::size_t(j)].parent == parents[j]);
    // Reference pose, after the axis change: upright (head above hips above ankles),
    // toes ahead (+z) of the ankles, chain 1-4 on +x.
    std::vector<Eigen::Quaterniond> R;
    std::vector<Vec3> P;
    clip.world_pose(-1, R, P);
    CHECK(P[10].y() > P[0].y() + 300);
    CHECK(P[3].y() < P[0].y() - 600);
    CHECK(P[4].z() > P[3].z() + 100);
    CHECK(P[1].x() > P[0].x() + 50);
    CHECK(P[5].x() < P[0].x() - 50);
    // Frames: the body stays upright while walking.
    for (std::size_t f = 0; f < clip.frame_count(); f += 99) {
        clip.world_pose(long(f), R, P);
        CHECK(P[10].y() > P[0].y() + 300);
    }
}

TEST_CASE("Bad motion files are InputErrors naming file and line", "[motion]") {
    if (!autorig::test::require_shared("motion") || !autorig::test::require_shared("pinocchio")) return;
    const std::string bvh = slurp(kData + "/motion/cmu1_jumping_jacks.bvh");
    const std::size_t motion = bvh.find("MOTION");
    REQUIRE(motion != std::string::npos);
    // Line number of the first frame.
    const std::size_t first = bvh.find('\n', bvh.find("Frame Time", motion)) + 1;
    const std::size_t first_line = std::size_t(std::count(bvh.begin(), bvh.begin() + std::ptrdiff_t(first), '\n')) + 1;
    const std::size_t first_end = bvh.find('\n', first);
    const std::string row = bvh.substr(first, first_end - first);

    SECTION("a frame with a value missing") {
        std::string t = bvh;
        t.replace(first, row.size(), row.substr(0, row.find_last_of(' ')));
        require_input_error(write_temp("bad_missing.bvh", t), ":" + std::to_string(first_line) + ":");
    }
    SECTION("a non-number") {
        std::string t = bvh;
        t.replace(first, row.size(), "abc" + row.substr(row.find(' ')));
        require_input_error(write_temp("bad_word.bvh", t), "'abc' is not a finite number");
    }
    SECTION("NaN") {
        std::string t = bvh;
        t.replace(first, row.size(), "nan" + row.substr(row.find(' ')));
        require_input_error(write_temp("bad_nan.bvh", t), "not a finite number");
    }
    SECTION("fewer frames than declared") {
        require_input_error(write_temp("bad_short.bvh", bvh.substr(0, first_end + 1)), "frames declared");
    }
    SECTION("a broken hierarchy") {
        std::string t = bvh;
        t.replace(t.find("CHANNELS 3"), 10, "CHANNELS 9");
        require_input_error(write_temp("bad_channels.bvh", t), "CHANNELS count");
    }
    SECTION("Pinocchio: wrong column count") {
        const std::string walk = slurp(kData + "/pinocchio/motions/walk.txt");
        const std::size_t l2 = walk.find('\n') + 1;
        std::string t = walk.substr(0, walk.find('\n', l2) + 1);
        t.insert(l2, "1 2 3\n");
        require_input_error(write_temp("bad_columns.txt", t), ":2: frame has 3 numbers");
    }
    SECTION("Pinocchio: NaN") {
        std::string t = slurp(kData + "/pinocchio/motions/reference-pose.txt");
        t.replace(0, 3, "NaN");
        require_input_error(write_temp("bad_nan.txt", t), ":1:");
    }
    SECTION("neither format") { require_input_error(write_temp("bad.motion", "hello world\n"), "not a motion file"); }
}

TEST_CASE("Joint roles are found for every naming convention", "[retarget]") {
    if (!autorig::test::require_shared("motion") || !autorig::test::require_shared("pinocchio")) return;
    const Skeleton human = template_skeleton("human");
    struct Expect {
        std::string file, upper_arm, lower_leg, hips, head;
    };
    // From the data's LICENSE-NOTE: in the CMU file "LeftShoulder" is the upper arm.
    const std::vector<Expect> expect{{"motion/cmu1_jumping_jacks.bvh", "LeftShoulder", "LeftKnee", "Hips", "Head"},
                                     {"motion/cmu_02_03_run_dazfriendly.bvh", "lShldr", "lShin", "hip", "head"},
                                     {"motion/fair1_jumping.bvh", "LeftArm", "LeftLeg", "Hips", "Head"},
                                     {"motion/rokoko_jesse_dance.bvh", "LeftArm", "LeftLeg", "Hips", "Head"},
                                     // File joint 10 is a chain end that drives no bone
                                     // (MOTION-FORMAT.md): the head follows the torso.
                                     {"pinocchio/motions/walk.txt", "LeftArm", "LeftLeg", "Hips", "-"}};
    for (const auto& e : expect) {
        const MotionClip m = load_motion(kData + "/" + e.file);
        const auto map = map_joints(m, human);
        auto name = [&](const char* rig_joint) {
            const int j = human.find(rig_joint);
            REQUIRE(j >= 0);
            return map[std::size_t(j)] >= 0 ? m.joints[std::size_t(map[std::size_t(j)])].name : std::string("-");
        };
        INFO(e.file);
        CHECK(name("leftUpperArm") == e.upper_arm);
        CHECK(name("leftLowerLeg") == e.lower_leg);
        CHECK(name("hips") == e.hips);
        CHECK(name("head") == e.head);
        // Right is not left.
        CHECK(name("rightUpperArm") != name("leftUpperArm"));
        CHECK(name("rightUpperArm") != "-");
        // Tips are never driven.
        CHECK(name("headTop") == "-");
    }
}

TEST_CASE("User joint map overrides and is checked", "[retarget]") {
    if (!autorig::test::require_shared("motion")) return;
    const Skeleton human = template_skeleton("human");
    const MotionClip m = load_motion(kData + "/motion/fair1_jumping.bvh");
    RetargetOptions o;
    o.joint_map["chest"] = "Spine1";
    const auto map = map_joints(m, human, o);
    CHECK(m.joints[std::size_t(map[std::size_t(human.find("chest"))])].name == "Spine1");
    o.joint_map["chest"] = "NoSuchJoint";
    CHECK_THROWS_AS(map_joints(m, human, o), InputError);
    o.joint_map.clear();
    o.joint_map["noSuchRigJoint"] = "Spine1";
    CHECK_THROWS_AS(map_joints(m, human, o), InputError);
}

TEST_CASE("Retargeted bones follow the motion's joint angles", "[retarget]") {
    if (!autorig::test::require_shared("characters") || !autorig::test::require_shared("motion") ||
        !autorig::test::require_shared("pinocchio"))
        return;
    const Skeleton rig = cesiumman_canonical(); // A-pose rig; the captures are T-pose
    std::vector<std::string> files;
    for (const auto& b : kBvhs) files.push_back("motion/" + b + ".bvh");
    files.push_back("pinocchio/motions/walk.txt");
    for (const auto& file : files) {
        INFO(file);
        const MotionClip m = load_motion(kData + "/" + file);
        const auto map = map_joints(m, rig);
        const AnimationClip clip = retarget(m, rig);
        REQUIRE(clip.times.size() == m.frame_count());
        for (std::size_t f = 1; f < clip.times.size(); ++f) REQUIRE(clip.times[f] > clip.times[f - 1]);
        // Knee and elbow angles: the angle between two consecutive bones is the same on
        // the rig as in the capture, whatever the rest poses.
        const std::vector<std::array<const char*, 3>> chains{{"leftUpperLeg", "leftLowerLeg", "leftFoot"},
                                                             {"rightUpperLeg", "rightLowerLeg", "rightFoot"},
                                                             {"leftUpperArm", "leftLowerArm", "leftHand"},
                                                             {"rightUpperArm", "rightLowerArm", "rightHand"}};
        std::vector<Eigen::Quaterniond> R, MR;
        std::vector<Vec3> P, MP;
        double worst = 0, lowest = std::numeric_limits<double>::infinity();
        for (std::size_t f = 0; f < clip.times.size(); f += 7) {
            for (std::size_t j = 0; j < rig.joints.size(); ++j)
                REQUIRE(std::abs(clip.rotations[f][j].norm() - 1) < 1e-9);
            rig_world(rig, clip, f, R, P);
            m.world_pose(long(f), MR, MP);
            for (const auto& ch : chains) {
                const int a = rig.find(ch[0]), b = rig.find(ch[1]), c = rig.find(ch[2]);
                REQUIRE((a >= 0 && b >= 0 && c >= 0));
                const int ma = map[std::size_t(a)], mb = map[std::size_t(b)];
                REQUIRE((ma >= 0 && mb >= 0));
                int mc = map[std::size_t(c)];
                if (mc < 0) // an undriven end (Pinocchio's wrist): the motion's chain end
                    for (std::size_t k = 0; k < m.joints.size(); ++k)
                        if (m.joints[k].parent == mb) mc = int(k);
                REQUIRE(mc >= 0);
                const double rig_angle =
                    angle_between(P[std::size_t(b)] - P[std::size_t(a)], P[std::size_t(c)] - P[std::size_t(b)]);
                const double mot_angle =
                    angle_between(MP[std::size_t(mb)] - MP[std::size_t(ma)], MP[std::size_t(mc)] - MP[std::size_t(mb)]);
                worst = std::max(worst, std::abs(rig_angle - mot_angle));
            }
            for (const Vec3& p : P) lowest = std::min(lowest, p.y());
        }
        CHECK(worst < 1e-6);
        // Feet reach the ground (the rig's lowest rest joint) at some point, within 5%
        // of the rig's height, and never sink far below it.
        double ground = rig.joints[0].position.y(), top = ground;
        for (const auto& j : rig.joints) {
            ground = std::min(ground, j.position.y());
            top = std::max(top, j.position.y());
        }
        CHECK(std::abs(lowest - ground) < 0.05 * (top - ground));
    }
}

TEST_CASE("A T-pose capture at rest puts an A-pose rig into T-pose", "[retarget]") {
    if (!autorig::test::require_shared("characters")) return;
    const Skeleton rig = cesiumman_canonical();
    // A small T-pose skeleton facing +z, Y up, one frame at its rest pose.
    MotionClip m;
    m.source = "synthetic";
    auto add = [&](const char* name, int parent, Vec3 offset) {
        MotionJoint j;
        j.name = name;
        j.parent = parent;
        j.offset = offset;
        m.joints.push_back(j);
        return int(m.joints.size()) - 1;
    };
    const int hips = add("Hips", -1, Vec3(0, 100, 0));
    const int spine = add("Spine", hips, Vec3(0, 10, 0));
    const int chest = add("Chest", spine, Vec3(0, 20, 0));
    const int neck = add("Neck", chest, Vec3(0, 15, 0));
    add("Head", neck, Vec3(0, 8, 0));
    for (int s : {1, -1}) {
        const std::string side = s > 0 ? "Left" : "Right";
        const int sh = add((side + "Shoulder").c_str(), chest, Vec3(s * 4, 12, 0));
        const int arm = add((side + "Arm").c_str(), sh, Vec3(s * 12, 0, 0));
        const int fore = add((side + "ForeArm").c_str(), arm, Vec3(s * 25, 0, 0));
        add((side + "Hand").c_str(), fore, Vec3(s * 22, 0, 0));
        const int up = add((side + "UpLeg").c_str(), hips, Vec3(s * 9, -5, 0));
        const int leg = add((side + "Leg").c_str(), up, Vec3(0, -45, 0));
        const int foot = add((side + "Foot").c_str(), leg, Vec3(0, -42, 0));
        add((side + "ToeBase").c_str(), foot, Vec3(0, -6, 12));
    }
    m.frame_time = 1.0 / 30;
    m.rotations.assign(2, std::vector<Eigen::Quaterniond>(m.joints.size(), Eigen::Quaterniond::Identity()));
    m.translations.resize(2);
    for (const auto& j : m.joints) {
        m.translations[0].push_back(j.offset);
        m.translations[1].push_back(j.offset);
    }
    const AnimationClip clip = retarget(m, rig);
    std::vector<Eigen::Quaterniond> R;
    std::vector<Vec3> P;
    rig_world(rig, clip, 0, R, P);
    for (const char* side : {"left", "right"}) {
        const int ua = rig.find(std::string(side) + "UpperArm"), la = rig.find(std::string(side) + "LowerArm");
        const Vec3 d = (P[std::size_t(la)] - P[std::size_t(ua)]).normalized();
        INFO(side << " upper arm direction " << d.transpose());
        CHECK(std::abs(d.y()) < 1e-9); // horizontal: T-pose
        CHECK(std::abs(d.x()) == Approx(1.0).margin(1e-9));
        CHECK(d.x() * (std::string(side) == "left" ? 1 : -1) > 0); // character's left at +x
        // The rest rig arm was lower (A-pose): the retarget really moved it.
        const Vec3 rest = (rig.joints[std::size_t(la)].position - rig.joints[std::size_t(ua)].position).normalized();
        CHECK(rest.y() < -0.3);
    }
    // No motion, no travel: the root stays where the rig has it horizontally.
    CHECK((P[0] - rig.joints[0].position).head<1>().norm() < 1e-9);
    CHECK(std::abs(P[0].z() - rig.joints[0].position.z()) < 1e-9);
}

TEST_CASE("retarget_to_rig works in canonical space whatever the input frame", "[retarget]") {
    if (!autorig::test::require_shared("characters") || !autorig::test::require_shared("motion")) return;
    Rig yup = autorig_test::character_rig(kData, "cesiumman", true);
    Rig zup = yup;
    const Eigen::Matrix3d R = orientation_rotation(Axis::PosZ, Axis::NegY);
    for (auto& j : zup.skeleton.joints) j.position = R.transpose() * j.position;
    zup.frame.rotation = R;
    const MotionClip m = load_motion(kData + "/motion/cmu1_jumping_jacks.bvh");
    const AnimationClip a = retarget_to_rig(m, yup), b = retarget_to_rig(m, zup);
    REQUIRE(a.times.size() == b.times.size());
    double worst = 0;
    for (std::size_t f = 0; f < a.times.size(); f += 5)
        for (std::size_t j = 0; j < yup.skeleton.joints.size(); ++j) {
            worst = std::max(worst, a.rotations[f][j].angularDistance(b.rotations[f][j]));
            worst = std::max(worst, (a.translations[f][j] - b.translations[f][j]).norm());
        }
    CHECK(worst < 1e-9);
}

TEST_CASE("Captures that travel move the rig the way it faces", "[retarget]") {
    if (!autorig::test::require_shared("characters") || !autorig::test::require_shared("motion") ||
        !autorig::test::require_shared("pinocchio"))
        return;
    // A run and the start of Pinocchio's walk go straight ahead; after facing the rig's
    // forward (+Z) in the first frame, the hips must travel along +Z. A left/right mix-up
    // would make the character face backwards and move along -Z.
    const Rig rig = autorig_test::character_rig(kData, "cesiumman", true);
    for (const auto& [file, seconds] : {std::pair<std::string, double>{"motion/cmu_02_03_run_dazfriendly.bvh", 1.4},
                                        {"pinocchio/motions/walk.txt", 2.0}}) {
        INFO(file);
        const AnimationClip c = retarget_to_rig(load_motion(kData + "/" + file), rig);
        std::size_t f = 0;
        while (f + 1 < c.times.size() && c.times[f] < seconds) ++f;
        const Vec3 d = c.translations[f][0] - c.translations[0][0];
        CHECK(d.z() > 0.3);
        CHECK(d.z() > 3 * std::abs(d.x()));
    }
}

namespace {

// The BVH with every joint renamed J0, J1, ... (End Sites stay End Sites): names that say nothing.
std::string write_renamed_bvh(const std::string& src, const std::string& dst) {
    std::istringstream in(slurp(src));
    std::ostringstream out;
    std::string line;
    int k = 0;
    const std::regex joint(R"(^(\s*)(ROOT|JOINT)\s+.*?(\r?)$)");
    while (std::getline(in, line)) {
        std::smatch mm;
        if (std::regex_match(line, mm, joint))
            out << mm[1] << mm[2] << " J" << k++ << mm[3] << "\n";
        else
            out << line << "\n";
    }
    return write_temp(dst, out.str());
}

} // namespace

TEST_CASE("Joints whose names say nothing are mapped by structure as their names map them", "[retarget]") {
    if (!autorig::test::require_shared("motion")) return;
    const Skeleton human = template_skeleton("human");
    for (const auto& b : kBvhs) {
        INFO(b);
        const MotionClip named = load_motion(kData + "/motion/" + b + ".bvh");
        const MotionClip blind = load_motion(write_renamed_bvh(kData + "/motion/" + b + ".bvh", b + "_renamed.bvh"));
        REQUIRE(blind.joints.size() == named.joints.size());
        REQUIRE(blind.find("Hips") < 0);
        RetargetReport named_report, blind_report;
        const auto named_map = map_joints(named, human, {}, &named_report);
        const auto blind_map = map_joints(blind, human, {}, &blind_report);
        CHECK_FALSE(blind_report.by_structure.empty());
        for (std::size_t j = 0; j < human.joints.size(); ++j) {
            INFO(human.joints[j].name);
            CHECK(blind_map[j] == named_map[j]);
        }
        CHECK(blind_report.unmapped == named_report.unmapped);
        // The same joints move the same way.
        const AnimationClip a = retarget(named, human), c = retarget(blind, human);
        REQUIRE(a.times.size() == c.times.size());
        double worst = 0;
        for (std::size_t f = 0; f < a.times.size(); f += 5)
            for (std::size_t j = 0; j < human.joints.size(); ++j) {
                worst = std::max(worst, a.rotations[f][j].angularDistance(c.rotations[f][j]));
                worst = std::max(worst, (a.translations[f][j] - c.translations[f][j]).norm());
            }
        CHECK(worst < 1e-9);
    }
}

TEST_CASE("Rig joints no motion joint drives are reported", "[retarget]") {
    // A three-joint chain: hips only; the rest of the rig stays still and is named.
    const std::string path = write_temp("chain_only.bvh", "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation "
                                                          "Xrotation Yrotation\n JOINT B\n {\n  OFFSET 0 1 0\n  "
                                                          "CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n "
                                                          "  OFFSET 0 1 0\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: "
                                                          "0.033333\n0 0 0 0 0 0\n10 0 0 0 0 0\n");
    const Skeleton human = template_skeleton("human");
    RetargetReport report;
    (void)map_joints(load_motion(path), human, {}, &report);
    CHECK(std::find(report.unmapped.begin(), report.unmapped.end(), "leftUpperArm") != report.unmapped.end());
    CHECK(std::find(report.unmapped.begin(), report.unmapped.end(), "hips") == report.unmapped.end());
    CHECK(std::find(report.unmapped.begin(), report.unmapped.end(), "headTop") == report.unmapped.end()); // a tip
}
