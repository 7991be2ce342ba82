// JCBB against individual-compatibility nearest neighbour on problems whose right answer is known by
// construction, and against brute force on small random problems.
#include "submap/jcbb.h"

#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <set>

#include "core/error.h"

namespace auvkit::submap {
namespace {

// Features known exactly, seen from a vehicle whose position estimate t_est has covariance P_t; an
// observation is z = L - t_true + n with noise R. Then nu(i, j) = z_i - (L_j - t_est), H = -I for the
// vehicle, so Cov(nu_a, nu_b) = P_t + [same observation] R: every innovation shares the vehicle error.
JcbbProblem vehicle_problem(const std::vector<Eigen::Vector3d>& features,
                            const std::vector<Eigen::Vector3d>& observations, const Eigen::Vector3d& t_est,
                            const Eigen::Matrix3d& P_t, const Eigen::Matrix3d& R) {
  JcbbProblem p;
  p.observations = observations.size();
  for (std::size_t i = 0; i < observations.size(); ++i) {
    for (std::size_t j = 0; j < features.size(); ++j) {
      p.candidates.push_back({i, j, observations[i] - (features[j] - t_est)});
    }
  }
  const auto K = static_cast<Eigen::Index>(p.candidates.size());
  p.innovation_covariance.resize(3 * K, 3 * K);
  for (Eigen::Index a = 0; a < K; ++a) {
    for (Eigen::Index b = 0; b < K; ++b) {
      Eigen::Matrix3d S = P_t;
      if (p.candidates[a].observation == p.candidates[b].observation) S += R;
      p.innovation_covariance.block<3, 3>(3 * a, 3 * b) = S;
    }
  }
  return p;
}

std::optional<std::size_t> feature_of(const JcbbProblem& p, const JcbbResult& r, std::size_t obs) {
  if (!r.pairing[obs]) return std::nullopt;
  return p.candidates[*r.pairing[obs]].feature;
}

TEST(JcbbOptions, DefaultsValidateAndBadValuesAreNamed) {
  EXPECT_EQ(JcbbOptions{}.check(), std::nullopt);
  JcbbOptions o;
  o.joint_probability = 1.5;
  ASSERT_TRUE(o.check());
  EXPECT_NE(o.check()->find("jcbb.joint_probability = 1.5"), std::string::npos);
  EXPECT_THROW(jcbb({}, o), core::UsageError);
}

TEST(Jcbb, PairsCorrectlyWhereNearestNeighbourTakesCloseLandmarksAndClutter) {
  // The vehicle estimate is 1.2 m short in x (sigma 1 m), so every true innovation is (-1.2, 0, 0).
  const Eigen::Vector3d t_est(0, 0, 0), e(1.2, 0, 0), t_true = t_est + e;
  const Eigen::Matrix3d P_t = Eigen::Vector3d(1.0, 1.0, 0.01).asDiagonal();
  const Eigen::Matrix3d R = 0.1 * 0.1 * Eigen::Matrix3d::Identity();
  // Features 0..3 are real; 4 and 5 are close landmarks placed exactly where features 1 and 3 appear to
  // be if one ignored the vehicle error (L - e), so their innovations are ~0 and nearest neighbour
  // prefers them.
  const std::vector<Eigen::Vector3d> features = {{0, 0, 10},
                                                 {10, 0, 10},
                                                 {0, 10, 10},
                                                 {10, 10, 10},
                                                 Eigen::Vector3d(10, 0, 10) - e,
                                                 Eigen::Vector3d(10, 10, 10) - e};
  const std::vector<Eigen::Vector3d> noise = {
      {0.05, -0.03, 0.02}, {-0.04, 0.02, 0.0}, {0.03, 0.05, -0.01}, {-0.02, -0.04, 0.03}};
  std::vector<Eigen::Vector3d> observations;
  for (int j = 0; j < 4; ++j) observations.push_back(features[j] - t_true + noise[j]);
  // Clutter (observation 4): right where feature 0 is predicted, 0.1 m off.
  observations.push_back(features[0] - t_est + Eigen::Vector3d(0.1, 0, 0));
  const JcbbProblem p = vehicle_problem(features, observations, t_est, P_t, R);

  // Expected by construction: observation i is feature i, the clutter is unpaired.
  const std::vector<std::optional<std::size_t>> truth = {0, 1, 2, 3, std::nullopt};
  const JcbbResult j = jcbb(p);
  const JcbbResult nn = nearest_neighbour(p);
  int jcbb_right = 0, nn_right = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    jcbb_right += feature_of(p, j, i) == truth[i];
    nn_right += feature_of(p, nn, i) == truth[i];
  }
  std::printf("JCBB %d of 5 right (%zu nodes), nearest neighbour %d of 5 right\n", jcbb_right, j.nodes,
              nn_right);
  EXPECT_EQ(jcbb_right, 5);
  EXPECT_TRUE(j.complete);
  EXPECT_EQ(j.pairings, 4u);
  // Nearest neighbour takes both close landmarks and pairs the clutter with feature 0.
  EXPECT_EQ(feature_of(p, nn, 1), 4u);
  EXPECT_EQ(feature_of(p, nn, 3), 5u);
  EXPECT_EQ(feature_of(p, nn, 4), 0u);
  EXPECT_EQ(nn_right, 2);
  // Its hypothesis fails the joint test that JCBB's passes.
  std::vector<std::size_t> nn_hypothesis;
  for (const auto& c : nn.pairing) {
    if (c) nn_hypothesis.push_back(*c);
  }
  EXPECT_FALSE(jointly_compatible(p, nn_hypothesis));
  std::vector<std::size_t> jcbb_hypothesis;
  for (const auto& c : j.pairing) {
    if (c) jcbb_hypothesis.push_back(*c);
  }
  EXPECT_TRUE(jointly_compatible(p, jcbb_hypothesis));
}

TEST(Jcbb, RejectsAHypothesisWhosePairingsAreOnlyIndividuallyCompatible) {
  // Four observations, each 1 m from its feature's prediction (vehicle sigma 1 m: individually fine),
  // but in four different directions: no common vehicle error explains two of them (R sigma 0.05 m).
  const Eigen::Matrix3d P_t = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d R = 0.05 * 0.05 * Eigen::Matrix3d::Identity();
  const std::vector<Eigen::Vector3d> features = {{0, 0, 10}, {20, 0, 10}, {0, 20, 10}, {20, 20, 10}};
  const std::vector<Eigen::Vector3d> offsets = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
  std::vector<Eigen::Vector3d> observations;
  for (int j = 0; j < 4; ++j) observations.push_back(features[j] + offsets[j]);
  const JcbbProblem p = vehicle_problem(features, observations, Eigen::Vector3d::Zero(), P_t, R);

  const JcbbResult nn = nearest_neighbour(p);
  EXPECT_EQ(nn.pairings, 4u);  // nearest neighbour accepts all four
  std::vector<std::size_t> all;
  for (const auto& c : nn.pairing) all.push_back(*c);
  EXPECT_FALSE(jointly_compatible(p, all));
  // Any two are already incompatible: the difference of two innovations (2 m) has covariance 2 R.
  EXPECT_FALSE(jointly_compatible(p, {*nn.pairing[0], *nn.pairing[1]}));
  const JcbbResult j = jcbb(p);
  EXPECT_EQ(j.pairings, 1u);  // a single pairing is all that survives
  EXPECT_EQ(j.individually_compatible, 4u);
}

TEST(Jcbb, FindsAsManyPairingsAsBruteForceOnRandomProblems) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  std::set<std::size_t> bests;  // the trials must not all have the same answer
  for (int trial = 0; trial < 40; ++trial) {
    // 5 observations, 4 features on a 1.5 m grid, vehicle sigma 1 m: many individually compatible pairs.
    std::vector<Eigen::Vector3d> features, observations;
    for (int j = 0; j < 4; ++j) features.emplace_back(1.5 * (j % 2), 1.5 * (j / 2), 10);
    const Eigen::Vector3d e(g(rng), g(rng), 0.1 * g(rng));
    for (int i = 0; i < 5; ++i) {
      observations.push_back(features[i % 4] - e + 0.3 * Eigen::Vector3d(g(rng), g(rng), g(rng)));
    }
    const JcbbProblem p =
        vehicle_problem(features, observations, Eigen::Vector3d::Zero(),
                        Eigen::Vector3d(1, 1, 0.01).asDiagonal(), 0.2 * 0.2 * Eigen::Matrix3d::Identity());
    // Brute force over every assignment (each observation: none or one unused feature).
    std::size_t best = 0;
    std::vector<std::size_t> hyp;
    std::vector<bool> used(4, false);
    std::function<void(std::size_t)> rec = [&](std::size_t i) {
      if (i == 5) {
        if (hyp.size() > best && jointly_compatible(p, hyp)) best = hyp.size();
        return;
      }
      rec(i + 1);
      for (std::size_t j = 0; j < 4; ++j) {
        if (used[j]) continue;
        used[j] = true;
        hyp.push_back(i * 4 + j);  // candidates are ordered (observation, feature)
        rec(i + 1);
        hyp.pop_back();
        used[j] = false;
      }
    };
    rec(0);
    // Brute force ignores the individual gate, so JCBB may find fewer only if a pairing of the best
    // hypothesis fails its individual gate; with these sigmas every chosen one passes (checked below).
    const JcbbResult r = jcbb(p);
    std::vector<std::size_t> chosen;
    for (const auto& c : r.pairing) {
      if (c) chosen.push_back(*c);
    }
    EXPECT_TRUE(jointly_compatible(p, chosen)) << "trial " << trial;
    EXPECT_EQ(r.pairings, best) << "trial " << trial;
    bests.insert(best);
  }
  EXPECT_GE(bests.size(), 2u);
}

TEST(Jcbb, BadProblemShapesAreUsageErrors) {
  JcbbProblem p;
  p.observations = 1;
  p.candidates.push_back({2, 0, Eigen::Vector3d::Zero()});
  p.innovation_covariance = Eigen::Matrix3d::Identity();
  try {
    jcbb(p);
    FAIL() << "no error";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("candidate 0 names observation 2 of 1"), std::string::npos);
  }
  p.candidates[0].observation = 0;
  p.innovation_covariance = Eigen::Matrix2d::Identity();
  EXPECT_THROW(jcbb(p), core::UsageError);
}

}  // namespace
}  // namespace auvkit::submap
