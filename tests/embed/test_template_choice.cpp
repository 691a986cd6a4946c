// choose_template: human for two feet on the ground, quadruped for four paws (or feet and a
// tail), on box figures and on the shared characters.
#include "test_util.h"

#include "autorig/embed/template_choice.h"
#include "autorig/pipeline/prepare_mesh.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <fstream>

using namespace autorig;
using autorig::test::require_shared;
using autorig::test::shared_data;

namespace {

// Boxes (min corner, max corner) as one triangle soup, +Y up.
struct Boxes {
    Points V = Points(0, 3);
    Triangles F = Triangles(0, 3);
    Boxes& add(const Vec3& lo, const Vec3& hi) {
        const Eigen::Index b = V.rows();
        V.conservativeResize(b + 8, 3);
        for (int i = 0; i < 8; ++i)
            V.row(b + i) = Vec3(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z()).transpose();
        const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
        const Eigen::Index f = F.rows();
        F.conservativeResize(f + 12, 3);
        for (int k = 0; k < 6; ++k) {
            F.row(f + 2 * k) << int(b) + q[k][0], int(b) + q[k][1], int(b) + q[k][2];
            F.row(f + 2 * k + 1) << int(b) + q[k][0], int(b) + q[k][2], int(b) + q[k][3];
        }
        return *this;
    }
};

// A box body on four legs; legs_under: how far the legs reach below the body.
Boxes quadruped(double length, double legs_under) {
    Boxes b;
    const double top = legs_under + 0.3;
    b.add({-0.15, legs_under, -length / 2}, {0.15, top, length / 2});
    for (double x : {-0.12, 0.08})
        for (double z : {-length / 2 + 0.02, length / 2 - 0.08})
            b.add({x, 0, z}, {x + 0.04, legs_under + 0.01, z + 0.06});
    b.add({-0.05, top - 0.1, length / 2}, {0.05, top + 0.15, length / 2 + 0.2}); // neck and head
    return b;
}

Boxes biped(double feet_apart) {
    Boxes b;
    b.add({-0.2, 0.9, -0.1}, {0.2, 1.5, 0.1});    // torso
    b.add({-0.1, 1.5, -0.1}, {0.1, 1.75, 0.1});   // head
    b.add({-0.4, 1.3, -0.05}, {-0.2, 1.4, 0.05}); // arms
    b.add({0.2, 1.3, -0.05}, {0.4, 1.4, 0.05});
    b.add({-feet_apart / 2 - 0.08, 0, -0.06}, {-feet_apart / 2 + 0.0, 0.9, 0.08}); // legs
    b.add({feet_apart / 2 - 0.0, 0, -0.06}, {feet_apart / 2 + 0.08, 0.9, 0.08});
    return b;
}

} // namespace

TEST_CASE("template choice: box figures on two feet are human, on four legs quadruped") {
    for (double apart : {0.1, 0.25, 0.4}) {
        INFO("biped, feet " << apart << " apart");
        const Boxes b = biped(apart);
        const TemplateChoice c = choose_template(b.V, b.F);
        CHECK(c.name == "human");
        CHECK(c.contacts == 2);
        CHECK(c.confidence > 0.9);
        REQUIRE(c.candidates.size() == 2);
        CHECK(c.candidates[0].score + c.candidates[1].score == Approx(1.0));
    }
    for (double length : {0.6, 1.0, 2.5}) // short, ordinary, long (a sauropod or a dachshund)
        for (double legs : {0.1, 0.4, 1.2}) {
            INFO("quadruped, length " << length << ", legs " << legs);
            const Boxes b = quadruped(length, legs);
            const TemplateChoice c = choose_template(b.V, b.F);
            CHECK(c.name == "quadruped");
            CHECK(c.contacts == 4);
        }
}

TEST_CASE("template choice: a tail on the ground still reads four-legged, a raised tail and a long body still biped") {
    Boxes rat = quadruped(1.0, 0.2);
    rat.add({-0.02, 0, -1.3}, {0.02, 0.03, -0.5}); // a tail lying behind
    CHECK(choose_template(rat.V, rat.F).name == "quadruped");
    // A dinosaur: two legs under a long horizontal body, its tail held up behind.
    Boxes rex;
    rex.add({-0.2, 0.8, -0.8}, {0.2, 1.2, 0.8});
    rex.add({-0.05, 0.9, -1.8}, {0.05, 1.0, -0.8});
    rex.add({-0.2, 0, -0.1}, {-0.1, 0.8, 0.1});
    rex.add({0.1, 0, -0.1}, {0.2, 0.8, 0.1});
    const TemplateChoice c = choose_template(rex.V, rex.F);
    CHECK(c.name == "human");
    CHECK(c.contacts == 2);
    // Feet together in one block (a robot, a statue): still not four-legged.
    Boxes block = biped(0.0);
    CHECK(choose_template(block.V, block.F).name == "human");
}

TEST_CASE("template choice: the same answer whatever the face order") {
    const Boxes b = quadruped(1.0, 0.4);
    Triangles reversed = b.F.colwise().reverse();
    const TemplateChoice a = choose_template(b.V, b.F), r = choose_template(b.V, reversed);
    CHECK(a.name == r.name);
    CHECK(a.contacts == r.contacts);
    REQUIRE(a.shares.size() == r.shares.size());
    for (std::size_t i = 0; i < a.shares.size(); ++i) CHECK(a.shares[i] == Approx(r.shares[i]).margin(1e-12));
}

TEST_CASE("template choice: the template of every shared character's map, and human for Pinocchio's meshes") {
    if (!require_shared("characters") || !require_shared("pinocchio")) return;
    const auto manifest = nlohmann::json::parse(std::ifstream(shared_data("characters/manifest.json")));
    int n = 0;
    for (const auto& [name, item] : manifest["items"].items()) {
        INFO(name);
        const auto map = nlohmann::json::parse(std::ifstream(shared_data("characters/" + name + ".map.json")));
        PrepareOptions po;
        po.up = parse_axis(item["up"].get<std::string>());
        po.forward = parse_axis(item["forward"].get<std::string>());
        const PreparedMesh p = prepare_mesh(shared_data("characters/" + name + ".obj"), po, 2);
        const TemplateChoice c = choose_template(p.frame.to_canonical(p.repaired.V), p.repaired.F);
        CHECK(c.name == map["template"].get<std::string>());
        ++n;
    }
    CHECK(n >= 19);
    for (const char* mesh : {"anime_female", "anime_male", "cheb", "human_female", "human_half_female",
                             "human_half_male", "human_male", "test"}) {
        INFO(mesh);
        const PreparedMesh p = prepare_mesh(shared_data(std::string("pinocchio/meshes/") + mesh + ".obj"), {}, 2);
        CHECK(choose_template(p.frame.to_canonical(p.repaired.V), p.repaired.F).name == "human");
    }
}
