#include "policy_export.hpp"

#include <aerograd/env/drone_env.hpp>
#include <aerograd/rl/crossq.hpp>
#include <aerograd/rl/dqn.hpp>
#include <aerograd/rl/droq.hpp>
#include <aerograd/rl/ppo.hpp>
#include <aerograd/rl/redq.hpp>
#include <aerograd/rl/sac.hpp>
#include <aerograd/rl/td3.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace ag::apps {
namespace {

std::vector<float> scale_factors(const std::vector<double>& factors, int obs_dim) {
  std::vector<float> f(static_cast<std::size_t>(obs_dim), 1.0f);
  // ObsScale multiplies by the factor cast to float: the same numbers here.
  for (std::size_t j = 0; j < factors.size() && j < f.size(); ++j) f[j] = static_cast<float>(factors[j]);
  return f;
}

std::vector<PolicyLayer> layers_of(const nn::MLP<float>& mlp) {
  std::vector<PolicyLayer> layers;
  for (int i = 0; i < mlp.num_layers(); ++i) {
    const bool last = i + 1 == mlp.num_layers();
    layers.push_back({mlp.layer(i).weight.value, mlp.layer(i).bias.value,
                      last ? mlp.output_activation() : mlp.hidden_activation()});
  }
  return layers;
}

// A float as a C99 constant that reads back as the same float: 9 significant
// digits, with a decimal point or exponent so that the f suffix is valid.
std::string c_float(float v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
  std::string s = buf;
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s + "f";
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

const char* activation_comment(nn::Activation a) {
  switch (a) {
    case nn::Activation::none: return "linear";
    case nn::Activation::relu: return "relu";
    case nn::Activation::tanh: return "tanh";
    case nn::Activation::sigmoid: return "sigmoid";
  }
  return "?";
}

// The activation applied to `v` as a C expression.
std::string activate(nn::Activation a, const std::string& v) {
  switch (a) {
    case nn::Activation::none: return v;
    case nn::Activation::relu: return "(" + v + " > 0.0f ? " + v + " : 0.0f)";
    case nn::Activation::tanh: return "tanhf(" + v + ")";
    case nn::Activation::sigmoid: return "(1.0f / (1.0f + expf(-" + v + ")))";
  }
  return v;
}

// Outputs computed together, as one vector per lane.
constexpr long kGroup = 8;

// The sum of `lanes` accumulators <name>0<index>, <name>1<index>, ... as Eigen's predux adds a
// packet: the upper half onto the lower half until one value is left
// (SSE, AVX, AVX-512DQ and NEON all reduce this way).
std::string lane_sum(long lanes, const std::string& name, const std::string& index) {
  std::vector<std::string> terms;
  for (long l = 0; l < lanes; ++l) {
    std::string t = name;
    t += std::to_string(l);
    t += index;
    terms.push_back(t);
  }
  while (terms.size() > 1) {
    const std::size_t half = terms.size() / 2;
    std::vector<std::string> next;
    for (std::size_t k = 0; k < half; ++k) {
      std::string t = half > 1 ? "(" : "";
      t += terms[k];
      t += " + ";
      t += terms[k + half];
      if (half > 1) t += ")";
      next.push_back(t);
    }
    terms = next;
  }
  return terms.front();
}

void append_array(std::string& out, const float* values, long count, int per_line, const std::string& indent) {
  for (long k = 0; k < count; ++k) {
    if (k % per_line == 0) out += indent;
    out += c_float(values[k]);
    out += k + 1 < count ? (k % per_line == per_line - 1 ? ",\n" : ", ") : "\n";
  }
}

}  // namespace

PolicyNetwork policy_network(rl::Agent& agent) {
  PolicyNetwork net;
  net.algo = agent.name();
  // The packet Eigen's float kernels use in this build (1: not vectorised)
  // and whether its pmadd is one fused instruction (x86 FMA, ARM FMA).
  net.packet = Eigen::internal::packet_traits<float>::Vectorizable ? Eigen::internal::packet_traits<float>::size : 1;
#if defined(EIGEN_VECTORIZE_FMA) || (defined(EIGEN_VECTORIZE_NEON) && defined(__ARM_FEATURE_FMA))
  net.fused = net.packet > 1;
#else
  net.fused = false;
#endif
  const int obs_dim = static_cast<int>(agent.observation_space().shape().at(0));
  if (auto* sac = dynamic_cast<rl::SacAgent*>(&agent)) {
    net.obs_scale = scale_factors(sac->config().obs_scale, obs_dim);
    net.layers = layers_of(sac->actor());
    // The actor's output is [mean, log sigma]: the deterministic action is
    // tanh of the mean, so only the mean's columns are kept.
    PolicyLayer& last = net.layers.back();
    last.weight = Mat<float>(last.weight.leftCols(env::kActDim));
    last.bias = Mat<float>(last.bias.leftCols(env::kActDim));
    net.head = PolicyHead::tanh;
  } else if (auto* crossq = dynamic_cast<rl::CrossQAgent*>(&agent)) {
    // SAC's actor and head (the critics' batch norms are not the policy's).
    net.obs_scale = scale_factors(crossq->config().obs_scale, obs_dim);
    net.layers = layers_of(crossq->actor());
    PolicyLayer& last = net.layers.back();
    last.weight = Mat<float>(last.weight.leftCols(env::kActDim));
    last.bias = Mat<float>(last.bias.leftCols(env::kActDim));
    net.head = PolicyHead::tanh;
  } else if (auto* droq = dynamic_cast<rl::DroqAgent*>(&agent)) {
    net.obs_scale = scale_factors(droq->config().obs_scale, obs_dim);  // SAC's actor and head
    net.layers = layers_of(droq->actor());
    PolicyLayer& last = net.layers.back();
    last.weight = Mat<float>(last.weight.leftCols(env::kActDim));
    last.bias = Mat<float>(last.bias.leftCols(env::kActDim));
    net.head = PolicyHead::tanh;
  } else if (auto* redq = dynamic_cast<rl::RedqAgent*>(&agent)) {
    net.obs_scale = scale_factors(redq->config().obs_scale, obs_dim);  // SAC's actor and head
    net.layers = layers_of(redq->actor());
    PolicyLayer& last = net.layers.back();
    last.weight = Mat<float>(last.weight.leftCols(env::kActDim));
    last.bias = Mat<float>(last.bias.leftCols(env::kActDim));
    net.head = PolicyHead::tanh;
  } else if (auto* td3 = dynamic_cast<rl::Td3Agent*>(&agent)) {
    net.obs_scale = scale_factors(td3->config().obs_scale, obs_dim);
    net.layers = layers_of(td3->actor());
    net.head = PolicyHead::identity;
  } else if (auto* ppo = dynamic_cast<rl::PpoAgent*>(&agent)) {
    net.obs_scale = scale_factors({}, obs_dim);
    net.layers = layers_of(ppo->actor());
    net.head = PolicyHead::clip;
  } else if (auto* dqn = dynamic_cast<rl::DqnAgent*>(&agent)) {
    net.obs_scale = scale_factors(dqn->config().obs_scale, obs_dim);
    net.layers = layers_of(dqn->q_network());
    net.head = PolicyHead::argmax;
    net.argmax_first = dqn->config().dueling ? 1 : 0;
  } else {
    throw std::invalid_argument("policy_network: agent '" + agent.name() + "' (allowed: sac, td3, crossq, redq, droq, ppo, dqn)");
  }
  return net;
}

bool valid_c_prefix(const std::string& prefix) {
  if (prefix.empty() || prefix.size() > 40) return false;
  if (!(std::isalpha(static_cast<unsigned char>(prefix[0])) || prefix[0] == '_')) return false;
  return std::all_of(prefix.begin(), prefix.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

namespace {

// The shield of env/shield.cpp in C99, operation for operation, in double.
std::string c_shield(const std::string& prefix, const std::string& P, bool tilted) {
  const std::string S = prefix + "_shield";
  // With the tilted rays (a policy of 24 observations) their 8 directions
  // too, their free distances from obs[16..23] (env/shield.cpp does the same).
  const std::string N = tilted ? "18" : "10";
  std::string c;
  c += "\n/* The map-free shield of docs/safety.md (env/shield.cpp in the library): for each sensed\n";
  c += std::string(" * direction e (the 8 rays; up, down") + (tilted ? "; the 8 tilted rays" : "") +
       ") with free distance d, the speed towards it after the step\n";
  c += " * must let the drone stop 0.1 m short at 2 m/s^2: e . u <= b = (s_max(d) / 0.95 - e . v) / 0.1,\n";
  c += " * s_max(d) = sqrt(0.1^2 + 4 (d - 0.1)) - 0.1. Outside: cyclic projection onto the violated\n";
  c += " * half-spaces and the box, or full braking, whichever violates least, never worse than u. */\n";
  c += "static const double " + S + "_dir[" + N + "][3] = {\n";
  c += "  {1, 0, 0}, {0.70710678118654752440, 0.70710678118654752440, 0}, {0, 1, 0},\n";
  c += "  {-0.70710678118654752440, 0.70710678118654752440, 0}, {-1, 0, 0},\n";
  c += "  {-0.70710678118654752440, -0.70710678118654752440, 0}, {0, -1, 0},\n";
  c += "  {0.70710678118654752440, -0.70710678118654752440, 0}, {0, 0, 1}, {0, 0, -1}";
  if (tilted) {
    const char* sd = "0.70710678118654752440";
    for (int k = 0; k < env::kNumTiltedRays; ++k) {
      const env::Vec3& d = env::tilted_ray_direction(k);
      auto comp = [&](double x) { return x == 0 ? std::string("0") : (x < 0 ? "-" : "") + std::string(sd); };
      c += std::string(",") + (k % 2 == 0 ? "\n " : "") + " {" + comp(d.x()) + ", " + comp(d.y()) + ", " + comp(d.z()) + "}";
    }
  }
  c += "};\n";
  c += "\nstatic double " + S + "_clip(double x) { return x < -1.0 ? -1.0 : (x > 1.0 ? 1.0 : x); }\n";
  c += "\nstatic double " + S + "_dot(int k, const double u[3]) {\n";
  c += "  return " + S + "_dir[k][0] * u[0] + " + S + "_dir[k][1] * u[1] + " + S + "_dir[k][2] * u[2];\n}\n";
  c += "\nstatic double " + S + "_violation(const double bound[" + N + "], const double u[3]) {\n";
  c += "  double c[3], worst = -HUGE_VAL;\n  int k;\n";
  c += "  for (k = 0; k < 3; ++k) c[k] = " + S + "_clip(u[k]);\n";
  c += "  for (k = 0; k < " + N + "; ++k) {\n";
  c += "    const double d = " + S + "_dot(k, c) - bound[k];\n";
  c += "    if (d > worst) worst = d;\n  }\n  return worst;\n}\n";
  c += "\nint " + S + "(const float obs[" + P + "_OBS_DIM], float altitude, float action[" + P + "_ACTION_DIM]) {\n";
  c += "  const double a = 2.0, dt = 0.05, margin = 0.1, inside = 1e-12;\n";
  c += "  double v[3], u[3], w[3], brake[3], bound[" + N + "], given, projected, braking;\n";
  c += "  const double *best;\n  int i, k, sweep;\n";
  c += "  for (i = 0; i < 3; ++i) {\n    v[i] = (double)obs[3 + i] * 3.0;\n    u[i] = action[i];\n  }\n";
  c += "  for (k = 0; k < " + N + "; ++k) {\n";
  if (tilted)
    c += "    const double free_m = k < 8 ? (double)obs[8 + k] * 3.0 : (k == 8 ? 5.0 - altitude : (k == 9 ? altitude + "
         "5.0 : (double)obs[6 + k] * 3.0));\n";
  else
    c += "    const double free_m = k < 8 ? (double)obs[8 + k] * 3.0 : (k == 8 ? 5.0 - altitude : altitude + 5.0);\n";
  c += "    const double room = free_m - margin;\n";
  c += "    const double s_max = room > 0 ? sqrt(a * dt * a * dt + 2 * a * room) - a * dt : 0.0;\n";
  c += "    bound[k] = (s_max / (1.0 - 0.05) - " + S + "_dot(k, v)) / (2.0 * dt);\n  }\n";
  c += "  given = " + S + "_violation(bound, u);\n";
  c += "  if (!(given > 0)) return 0; /* inside the envelope (or not a number): as it is */\n";
  c += "  for (i = 0; i < 3; ++i) w[i] = " + S + "_clip(u[i]);\n";
  c += "  for (sweep = 0; sweep < 20 && " + S + "_violation(bound, w) > inside; ++sweep) {\n";
  c += "    for (k = 0; k < " + N + "; ++k) {\n";
  c += "      const double over = " + S + "_dot(k, w) - bound[k];\n";
  c += "      if (over > 0)\n        for (i = 0; i < 3; ++i) w[i] -= over * " + S + "_dir[k][i];\n    }\n";
  c += "    for (i = 0; i < 3; ++i) w[i] = " + S + "_clip(w[i]);\n  }\n";
  c += "  projected = " + S + "_violation(bound, w);\n";
  c += "  best = w;\n";
  c += "  if (!(projected <= (inside < given ? inside : given))) {\n";
  c += "    for (i = 0; i < 3; ++i) brake[i] = " + S + "_clip(-v[i] / (2.0 * dt));\n";
  c += "    braking = " + S + "_violation(bound, brake);\n";
  c += "    if (braking < projected) best = brake;\n";
  c += "    if ((projected < braking ? projected : braking) > given) return 0; /* never worse than u */\n  }\n";
  c += "  k = 0;\n";
  c += "  for (i = 0; i < 3; ++i) {\n";
  c += "    const float f = (float)best[i];\n";
  c += "    if (f != action[i]) k = 1;\n";
  c += "    action[i] = f;\n  }\n";
  c += "  return k;\n}\n";
  return c;
}

}  // namespace

CSource generate_c_policy(const PolicyNetwork& net, const std::string& prefix, const std::string& provenance,
                          bool shield) {
  if (!valid_c_prefix(prefix))
    throw std::invalid_argument("prefix '" + prefix +
                                "': must be a C identifier ([A-Za-z_][A-Za-z0-9_]*, at most 40 characters)");
  if (net.layers.empty()) throw std::invalid_argument("generate_c_policy: the network has no layers");
  for (std::size_t i = 0; i < net.layers.size(); ++i)
    if (!net.layers[i].weight.allFinite() || !net.layers[i].bias.allFinite())
      throw std::invalid_argument("generate_c_policy: layer " + std::to_string(i) + " holds NaN or infinity");
  const std::string P = upper(prefix);
  const bool discrete = net.head == PolicyHead::argmax;
  const int out_dim = net.output_dim();

  std::string shape;
  for (std::size_t i = 0; i < net.layers.size(); ++i)
    shape += (i == 0 ? std::to_string(net.layers[i].weight.rows()) : std::string()) + " -> " +
             std::to_string(net.layers[i].weight.cols()) + " " + activation_comment(net.layers[i].activation);
  const char* head_text = net.head == PolicyHead::tanh   ? "action = tanh(output)"
                          : net.head == PolicyHead::clip ? "action = output clipped to [-1, 1]"
                          : net.head == PolicyHead::identity
                              ? "action = output"
                              : "action index = argmax of the 27 action values; action = its u";

  // ---------------------------------------------------------------- header
  std::string h;
  h += "/* " + prefix + ".h: a " + net.algo + " policy exported by `aerograd export`.\n";
  h += " * " + provenance + "\n";
  h += " * Network: " + shape + "; " + head_text + ".\n";
  h += " * C99, no allocation, no global state, re-entrant; nothing from libm beyond tanhf/expf/sqrtf.\n";
  h += " * The observation is the environment's 16 values, unscaled: the observation\n";
  h += " * scale of the run's preset (" + prefix + "_obs_scale) is applied inside. */\n";
  h += "#ifndef " + P + "_H\n#define " + P + "_H\n\n";
  h += "#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n";
  h += "#define " + P + "_OBS_DIM " + std::to_string(net.obs_scale.size()) + "\n";
  h += "#define " + P + "_ACTION_DIM " + std::to_string(env::kActDim) + "\n";
  h += "#define " + P + "_OUTPUT_DIM " + std::to_string(out_dim) + " /* values " + prefix + "_network writes */\n";
  h += "#define " + P + "_DISCRETE " + std::string(discrete ? "1" : "0") + "\n";
  if (discrete) h += "#define " + P + "_NUM_ACTIONS " + std::to_string(env::kNumDiscreteActions) + "\n";
  h += "\n/* Factor per observation component, applied before the first layer. */\n";
  h += "extern const float " + prefix + "_obs_scale[" + P + "_OBS_DIM];\n\n";
  h += "/* The network's output (after the last layer's activation) for one observation. */\n";
  h += "void " + prefix + "_network(const float obs[" + P + "_OBS_DIM], float out[" + P + "_OUTPUT_DIM]);\n\n";
  if (discrete) {
    h += "/* The greedy action's index i in [0, 27) (i = 9 ix + 3 iy + iz); when action is\n";
    h += " * not NULL, also its u = (ix - 1, iy - 1, iz - 1). Ties go to the lowest index. */\n";
    h += "int " + prefix + "_act(const float obs[" + P + "_OBS_DIM], float action[" + P + "_ACTION_DIM]);\n";
  } else {
    h += "/* The deterministic action u in [-1, 1]^3. */\n";
    h += "void " + prefix + "_act(const float obs[" + P + "_OBS_DIM], float action[" + P + "_ACTION_DIM]);\n";
  }
  if (shield) {
    h += "\n/* The map-free shield (docs/safety.md): corrects the command action (u in [-1, 1]^3,\n";
    h += " * e.g. from " + prefix + "_act) in place from what the drone senses: obs, the observation the\n";
    h += " * policy read (its 8 rays and its velocity), and its altitude z in metres. An action\n";
    h += " * inside the braking envelope is left as it is. Returns 1 when it changed the action. */\n";
    h += "int " + prefix + "_shield(const float obs[" + P + "_OBS_DIM], float altitude, float action[" + P +
         "_ACTION_DIM]);\n";
  }
  h += "\n/* The flight controller's command for an action (docs/quadrotor.md, \"The setpoint mapping\").\n";
  h += " * The policy was trained on the environment's point mass, where u is an acceleration\n";
  h += " * a = 2u m/s^2 applied at 20 Hz as v' = (v + a dt)(1 - zeta), |v'| <= 3 m/s (dt = 0.05 s,\n";
  h += " * zeta = 0.05). A flight controller takes velocity setpoints instead, so that step is run\n";
  h += " * on the last setpoint: call this once per 20 Hz decision, after " + prefix + "_act;\n";
  h += " * velocity_setpoint holds the last setpoint on entry (zero at the first decision, the\n";
  h += " * drone hovering) and the next one on return, acceleration_feedforward receives\n";
  h += " * (v' - v) / dt. Send both, as in MAVLink's SET_POSITION_TARGET_LOCAL_NED (velocity and\n";
  h += " * acceleration fields, PX4's offboard mode), in the flight controller's frame: the arena's\n";
  h += " * axes are x, y and z up, so in NED they are (x, -y, -z) when x points north. The\n";
  h += " * observation's velocity (obs[3..5] = v / 3) is the drone's measured one, not this setpoint. */\n";
  h += "#define " + P + "_DECISION_DT 0.05f      /* s, 20 Hz */\n";
  h += "#define " + P + "_ACCEL_SCALE 2.0f       /* a = 2u, m/s^2 */\n";
  h += "#define " + P + "_POINT_MASS_DRAG 0.05f  /* zeta */\n";
  h += "#define " + P + "_MAX_SPEED 3.0f         /* m/s */\n";
  h += "void " + prefix + "_velocity_setpoint(const float action[" + P +
       "_ACTION_DIM], float velocity_setpoint[3], float acceleration_feedforward[3]);\n";
  h += "\n#ifdef __cplusplus\n}\n#endif\n\n#endif /* " + P + "_H */\n";

  // ---------------------------------------------------------------- source
  std::string c;
  c += "/* " + prefix + ".c: a " + net.algo + " policy exported by `aerograd export`; see " + prefix + ".h.\n";
  c += " * " + provenance + "\n";
  c += " * Each layer computes y = x W + b, then its activation. */\n";
  c += "#include \"" + prefix + ".h\"\n";
  c += "\n#include <math.h>\n";  // tanhf, expf, fmaf; sqrtf of the setpoint mapping
  c += "\n/* The library's arithmetic for one input row (Eigen's matrix-vector product in the\n";
  c += " * build that exported this): each output sums its " + std::to_string(net.packet) +
       " lanes, lane l taking inputs l, l + " + std::to_string(net.packet) + ", ...\n";
  if (net.fused) {
    c += " * with fused multiply-adds, then adds the lanes pairwise. " + P + "_MADD is fmaf where that is one\n";
    c += " * instruction (FP_FAST_FMAF); elsewhere the same in double, where the product of two floats\n";
    c += " * is exact, so the only difference is a rare double rounding of the sum (one ulp). */\n";
    c += "#if defined(FP_FAST_FMAF)\n";
    c += "#define " + P + "_MADD(a, b, c) fmaf((a), (b), (c))\n";
    c += "#else\n";
    c += "#define " + P + "_MADD(a, b, c) ((float)((double)(a) * (double)(b) + (double)(c)))\n";
    c += "#endif\n";
  } else {
    c += " * with the product rounded before the sum, then adds the lanes pairwise (the casts keep a\n";
    c += " * compiler from fusing the two). */\n";
    c += "#define " + P + "_MADD(a, b, c) ((float)((double)(float)((a) * (b)) + (double)(c)))\n";
  }
  c += "\n/* The loops over a group's outputs (r) are what the compiler turns into vector operations.\n";
  c += " * GCC at -O3 unrolls them completely first and then keeps the accumulators as scalars, 8 times\n";
  c += " * slower; 'GCC unroll 1' keeps each a loop, so -O2 and -O3 vectorise them alike. */\n";
  c += "#if defined(__GNUC__) && !defined(__clang__)\n";
  c += "#define " + P + "_VECTOR_LOOP _Pragma(\"GCC unroll 1\")\n";
  c += "#else\n";
  c += "#define " + P + "_VECTOR_LOOP\n";
  c += "#endif\n";
  c += "\nconst float " + prefix + "_obs_scale[" + P + "_OBS_DIM] = {\n";
  append_array(c, net.obs_scale.data(), static_cast<long>(net.obs_scale.size()), 8, "  ");
  c += "};\n";
  // Weights in groups of kGroup outputs: for each input j, the group's
  // weights of j side by side, so that a group's sums advance as vectors
  // (one vector per lane, across the group's outputs).
  for (std::size_t l = 0; l < net.layers.size(); ++l) {
    const PolicyLayer& layer = net.layers[l];
    const long in = layer.weight.rows(), out = layer.weight.cols();
    const std::string L = std::to_string(l);
    c += "\n/* layer " + L + ": " + std::to_string(in) + " -> " + std::to_string(out) + ", " +
         activation_comment(layer.activation) + ". The weight of input j for output o is at\n";
    c += " * (o - o % " + std::to_string(kGroup) + ") * " + std::to_string(in) + " + j * " + std::to_string(kGroup) +
         " + o % " + std::to_string(kGroup) + " in the groups of " + std::to_string(kGroup) +
         " outputs, and at o * " + std::to_string(in) + " + j for the\n * outputs after the last such group. */\n";
    c += "static const float " + prefix + "_w" + L + "[" + std::to_string(in * out) + "] = {\n";
    std::vector<float> flat;
    flat.reserve(static_cast<std::size_t>(in * out));
    const long full_groups = out / kGroup * kGroup;
    for (long first = 0; first < full_groups; first += kGroup)
      for (long j = 0; j < in; ++j)
        for (long r = 0; r < kGroup; ++r) flat.push_back(layer.weight(j, first + r));
    // The outputs after the last full group (an output head of 3, say): each
    // output's weights in input order, so that its lanes advance as one vector.
    for (long o = full_groups; o < out; ++o)
      for (long j = 0; j < in; ++j) flat.push_back(layer.weight(j, o));
    append_array(c, flat.data(), static_cast<long>(flat.size()), 8, "  ");
    c += "};\n";
    c += "static const float " + prefix + "_b" + L + "[" + std::to_string(out) + "] = {\n";
    append_array(c, layer.bias.data(), out, 8, "  ");
    c += "};\n";
  }
  for (std::size_t l = 0; l < net.layers.size(); ++l) {
    const PolicyLayer& layer = net.layers[l];
    const long in = layer.weight.rows(), out = layer.weight.cols();
    const std::string L = std::to_string(l), IN = std::to_string(in), OUT = std::to_string(out);
    const long lanes = net.packet, full = in / lanes * lanes;
    const std::string W = prefix + "_w" + L, B = prefix + "_b" + L;
    const long groups = out / kGroup, rest = out % kGroup;
    c += "\nstatic void " + prefix + "_layer" + L + "(const float x[" + IN + "], float y[" + OUT + "]) {\n";
    c += std::string("  int j, r") + (groups > 0 ? ", o" : "") + (rest > 0 ? ", l" : "") + ";\n";
    if (groups > 0) {
      // Groups of kGroup outputs from output o. v<l>[r] is lane l of output
      // o + r: the sum over inputs l, l + lanes, ... Output by output, the
      // same operations as Eigen's kernel.
      const std::string G = std::to_string(kGroup);
      c += "  for (o = 0; o < " + std::to_string(groups * kGroup) + "; o += " + G + ") {\n";
      c += "    const float *w = " + W + " + (o) * " + IN + ";\n";
      for (long l2 = 0; l2 < lanes; ++l2) c += "    float v" + std::to_string(l2) + "[" + G + "];\n";
      c += "    " + P + "_VECTOR_LOOP for (r = 0; r < " + G + "; ++r) {\n";
      for (long l2 = 0; l2 < lanes; ++l2) c += "      v" + std::to_string(l2) + "[r] = 0.0f;\n";
      c += "    }\n";
      if (full > 0) {
        c += "    for (j = 0; j < " + std::to_string(full) + "; j += " + std::to_string(lanes) + ") {\n";
        for (long l2 = 0; l2 < lanes; ++l2) {
          const std::string Lx = std::to_string(l2);
          c += "      " + P + "_VECTOR_LOOP for (r = 0; r < " + G + "; ++r) v" + Lx + "[r] = " + P + "_MADD(w[(j + " +
               Lx + ") * " + G + " + r], x[j + " + Lx + "], v" + Lx + "[r]);\n";
        }
        c += "    }\n";
      }
      c += "    " + P + "_VECTOR_LOOP for (r = 0; r < " + G + "; ++r) {\n";
      c += "      float s = " + lane_sum(lanes, "v", "[r]") + ";\n";
      if (full < in)
        c += "      for (j = " + std::to_string(full) + "; j < " + IN + "; ++j) s += w[j * " + G + " + r] * x[j];\n";
      c += "      s += " + B + "[o + r];\n";
      c += "      y[o + r] = " + activate(layer.activation, "s") + ";\n";
      c += "    }\n";
      c += "  }\n";
    }
    if (rest > 0) {
      // Fewer outputs than a group: a vector across the group's outputs
      // would be mostly empty, so each output's lanes advance as one vector
      // instead (v[r][l]: lane l of output first + r), its weights in input
      // order. Output by output, the same operations as the groups'.
      const std::string first = std::to_string(groups * kGroup), R = std::to_string(rest),
                        LN = std::to_string(lanes);
      c += "  {\n";
      c += "    const float *w = " + W + " + " + first + " * " + IN + ";\n";
      c += "    float v[" + R + "][" + LN + "];\n";
      c += "    for (r = 0; r < " + R + "; ++r) {\n";
      c += "      " + P + "_VECTOR_LOOP for (l = 0; l < " + LN + "; ++l) v[r][l] = 0.0f;\n";
      c += "    }\n";
      if (full > 0) {
        c += "    for (j = 0; j < " + std::to_string(full) + "; j += " + LN + ") {\n";
        c += "      for (r = 0; r < " + R + "; ++r) {\n";
        c += "        " + P + "_VECTOR_LOOP for (l = 0; l < " + LN + "; ++l) v[r][l] = " + P + "_MADD(w[r * " + IN +
             " + j + l], x[j + l], v[r][l]);\n";
        c += "      }\n";
        c += "    }\n";
      }
      c += "    for (r = 0; r < " + R + "; ++r) {\n";
      c += "      float s = " + lane_sum(lanes, "v[r][", "]") + ";\n";
      if (full < in)
        c += "      for (j = " + std::to_string(full) + "; j < " + IN + "; ++j) s += w[r * " + IN + " + j] * x[j];\n";
      c += "      s += " + B + "[" + first + " + r];\n";
      c += "      y[" + first + " + r] = " + activate(layer.activation, "s") + ";\n";
      c += "    }\n";
      c += "  }\n";
    }
    if (full == 0 || full == in) c += "  (void)j;\n";
    c += "}\n";
  }
  c += "\nvoid " + prefix + "_network(const float obs[" + P + "_OBS_DIM], float out[" + P + "_OUTPUT_DIM]) {\n";
  c += "  float x[" + P + "_OBS_DIM];\n";
  for (std::size_t l = 0; l + 1 < net.layers.size(); ++l)
    c += "  float h" + std::to_string(l) + "[" + std::to_string(net.layers[l].weight.cols()) + "];\n";
  c += "  int i;\n";
  c += "  for (i = 0; i < " + P + "_OBS_DIM; ++i) x[i] = obs[i] * " + prefix + "_obs_scale[i];\n";
  for (std::size_t l = 0; l < net.layers.size(); ++l) {
    // Through snprintf: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string&&.
    char src[32] = "x", dst[32] = "out";
    if (l > 0) std::snprintf(src, sizeof src, "h%zu", l - 1);
    if (l + 1 < net.layers.size()) std::snprintf(dst, sizeof dst, "h%zu", l);
    c += "  " + prefix + "_layer" + std::to_string(l) + "(" + src + ", " + dst + ");\n";
  }
  c += "}\n";
  if (discrete) {
    const std::string first = std::to_string(net.argmax_first);
    c += "\nint " + prefix + "_act(const float obs[" + P + "_OBS_DIM], float action[" + P + "_ACTION_DIM]) {\n";
    c += "  float out[" + P + "_OUTPUT_DIM];\n";
    c += "  int i, best = 0;\n";
    c += "  " + prefix + "_network(obs, out);\n";
    c += "  for (i = 1; i < " + P + "_NUM_ACTIONS; ++i)\n";
    c += "    if (out[" + first + " + i] > out[" + first + " + best]) best = i;\n";
    c += "  if (action) {\n";
    c += "    action[0] = (float)(best / 9 - 1);\n";
    c += "    action[1] = (float)((best / 3) % 3 - 1);\n";
    c += "    action[2] = (float)(best % 3 - 1);\n";
    c += "  }\n";
    c += "  return best;\n";
    c += "}\n";
  } else {
    c += "\nvoid " + prefix + "_act(const float obs[" + P + "_OBS_DIM], float action[" + P + "_ACTION_DIM]) {\n";
    c += "  float out[" + P + "_OUTPUT_DIM];\n";
    c += "  int i;\n";
    c += "  " + prefix + "_network(obs, out);\n";
    c += "  for (i = 0; i < " + P + "_ACTION_DIM; ++i) ";
    if (net.head == PolicyHead::tanh) c += "action[i] = tanhf(out[i]);\n";
    else if (net.head == PolicyHead::clip) c += "action[i] = out[i] < -1.0f ? -1.0f : (out[i] > 1.0f ? 1.0f : out[i]);\n";
    else c += "action[i] = out[i];\n";
    c += "}\n";
  }
  if (shield) c += c_shield(prefix, P, net.obs_scale.size() == static_cast<std::size_t>(env::kTiltedObsDim));
  c += "\nvoid " + prefix + "_velocity_setpoint(const float action[" + P +
       "_ACTION_DIM], float velocity_setpoint[3], float acceleration_feedforward[3]) {\n";
  c += "  float v[3], speed2 = 0.0f;\n";
  c += "  int i;\n";
  c += "  for (i = 0; i < 3; ++i) {\n";
  c += "    const float u = action[i] < -1.0f ? -1.0f : (action[i] > 1.0f ? 1.0f : action[i]);\n";
  c += "    v[i] = (velocity_setpoint[i] + " + P + "_ACCEL_SCALE * u * " + P + "_DECISION_DT) * (1.0f - " + P +
       "_POINT_MASS_DRAG);\n";
  c += "    speed2 += v[i] * v[i];\n";
  c += "  }\n";
  c += "  if (speed2 > " + P + "_MAX_SPEED * " + P + "_MAX_SPEED) {\n";
  c += "    const float scale = " + P + "_MAX_SPEED / sqrtf(speed2);\n";
  c += "    for (i = 0; i < 3; ++i) v[i] *= scale;\n";
  c += "  }\n";
  c += "  for (i = 0; i < 3; ++i) {\n";
  c += "    acceleration_feedforward[i] = (v[i] - velocity_setpoint[i]) / " + P + "_DECISION_DT;\n";
  c += "    velocity_setpoint[i] = v[i];\n";
  c += "  }\n";
  c += "}\n";
  return {h, c};
}

}  // namespace ag::apps
