#!/usr/bin/env python3
"""Independent PyTorch reference for the SAC-v1 losses, gradients and consecutive updates.

Writes tests/reference/sac_v1_fixture.json, read by tests/sac_reference.rs. Regenerate with

    python3 tests/reference/sac_reference.py        # needs torch and numpy (pip install torch numpy)

Everything is computed in float64 from float32 inputs (weights, batch, noise), so the fixture is
the exact value the Rust f32 code must approximate. Small networks: obs 5, action 2, policy
3 hidden layers of 16, soft Q / value 2 hidden layers of 16, Leaky-ReLU slope 0.2, batch 7.

Formulas (SAC v1, Haarnoja et al. 2018, the paper's eqs. 1-8):
  u = mean + exp(log_std) * eps,  a = tanh(u),  log_std clamped to [LOG_STD_MIN, LOG_STD_MAX]
  log pi = sum(-eps^2/2 - log_std - ln(2 pi)/2) - sum(2 (ln 2 - u - softplus(-2u)))
  J_V  = 1/2 mean (V(s) - stopgrad(min(Q1,Q2)(s,a) - alpha log pi))^2
  J_Qi = 1/2 mean (Qi(s,a_buf) - stopgrad(r + gamma (1 - terminated) Vbar(s')))^2
  J_pi = mean(alpha log pi - min(Q1,Q2)(s,a))      (gradient w.r.t. the policy only)
  J_alpha = -log_alpha * (mean log pi + target_entropy)   (log pi detached)
All gradients are taken at the same parameters; then one Adam step per network (and for
log_alpha when tuned) and Vbar <- tau V + (1 - tau) Vbar.

Updates: the tuned case takes UPDATES consecutive updates from the same start, each on its own
batch and noise (`steps`), with one torch.optim.Adam per network (and for log_alpha) kept across
them; after each it records every parameter and both Adam moments (exp_avg, exp_avg_sq). From
zero moments the first step is lr * g / (|g| + eps) whatever the betas are, so only the later
steps tell a wrong beta, bias correction or a moment that is not carried over. The fixed case
takes one update (its alpha path), to keep the file small.
Layout: weights as Burn stores them, [d_input, d_output] row-major (PyTorch's weight transposed).
Computed values are written to 9 significant digits (relative 5e-10, far below the tests'
1e-5); the inputs are written exactly.
"""
import json
import math
import os

import numpy as np
import torch
import torch.nn.functional as F

OBS, ACT, WIDTH, BATCH = 5, 2, 16, 7
PI_LAYERS, QV_LAYERS = 3, 2
SLOPE = 0.2
LOG_STD_MIN, LOG_STD_MAX = -0.5, 0.5  # narrow, so that some log-stds hit the clamp
GAMMA, TAU, LR, ADAM_EPS = 0.99, 0.01, 1e-3, 1e-8
UPDATES = 3


def r(x):
    """A computed value (or list of them) to 9 significant digits."""
    if isinstance(x, list):
        return [r(v) for v in x]
    return float("%.9g" % x)


def make_mlp(rng, d_in, n_hidden, d_out, out_scale=1.0):
    """Layers as float32 numpy (weight [in, out], bias [out]), U(+-1/sqrt(fan_in)) init."""
    sizes = [(d_in, WIDTH)] + [(WIDTH, WIDTH)] * (n_hidden - 1) + [(WIDTH, d_out)]
    layers = []
    for k, (i, o) in enumerate(sizes):
        bound = 1.0 / math.sqrt(i)
        scale = out_scale if k == len(sizes) - 1 else 1.0
        w = (rng.uniform(-bound, bound, size=(i, o)) * scale).astype(np.float32)
        b = (rng.uniform(-bound, bound, size=(o,)) * scale).astype(np.float32)
        layers.append((w, b))
    return layers


def params(layers):
    return [(torch.tensor(w, dtype=torch.float64, requires_grad=True),
             torch.tensor(b, dtype=torch.float64, requires_grad=True)) for w, b in layers]


def forward(ps, x):
    for k, (w, b) in enumerate(ps):
        x = x @ w + b
        if k < len(ps) - 1:
            x = F.leaky_relu(x, SLOPE)
    return x


def flat(ps):
    return [p for pair in ps for p in pair]


def as_json(ps, exact=False):
    out = (lambda x: x) if exact else r
    return [dict(d_input=w.shape[0], d_output=w.shape[1],
                 weight=out(w.detach().reshape(-1).tolist()), bias=out(b.detach().tolist()))
            for w, b in ps]


def grads_json(ps):
    return [dict(weight=r(w.grad.reshape(-1).tolist()), bias=r(b.grad.tolist())) for w, b in ps]


def moments_json(opt, ps):
    """Adam's first and second moments of each layer's weight and bias."""
    def m_v(p):
        state = opt.state[p]
        return dict(m=r(state["exp_avg"].reshape(-1).tolist()),
                    v=r(state["exp_avg_sq"].reshape(-1).tolist()))
    return [dict(weight=m_v(w), bias=m_v(b)) for w, b in ps]


def losses(nets, log_alpha, step, target_entropy):
    """The SAC-v1 losses at the current parameters on one step's batch and noise."""
    pi, q1, q2, v, vt = (nets[k] for k in ("policy", "q1", "q2", "v", "v_target"))
    batch, eps = step["batch"], step["eps"]
    s, a_buf, r_, s2, term = (torch.tensor(batch[k], dtype=torch.float64)
                              for k in ("obs", "actions", "rewards", "next_obs", "terminated"))
    s, a_buf, s2 = s.reshape(BATCH, OBS), a_buf.reshape(BATCH, ACT), s2.reshape(BATCH, OBS)
    r_, term = r_.reshape(BATCH, 1), term.reshape(BATCH, 1)
    e = torch.tensor(eps, dtype=torch.float64).reshape(BATCH, ACT)
    alpha = log_alpha.detach().exp()

    out = forward(pi, s)
    mean, log_std = out[:, :ACT], out[:, ACT:].clamp(LOG_STD_MIN, LOG_STD_MAX)
    u = mean + log_std.exp() * e
    a_new = torch.tanh(u)
    log_prob = ((-0.5 * e ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(1, keepdim=True)
                - (2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))).sum(1, keepdim=True))
    sa_new = torch.cat([s, a_new], 1)
    min_q_new = torch.min(forward(q1, sa_new), forward(q2, sa_new))

    v_target = (min_q_new - alpha * log_prob).detach()
    v_loss = 0.5 * ((forward(v, s) - v_target) ** 2).mean()
    with torch.no_grad():
        q_target = r_ + GAMMA * (1.0 - term) * forward(vt, s2)
    sa = torch.cat([s, a_buf], 1)
    q1_loss = 0.5 * ((forward(q1, sa) - q_target) ** 2).mean()
    q2_loss = 0.5 * ((forward(q2, sa) - q_target) ** 2).mean()
    policy_loss = (alpha * log_prob - min_q_new).mean()
    alpha_loss = -(log_alpha * (log_prob.detach().mean() + target_entropy))
    return dict(v=v_loss, q1=q1_loss, q2=q2_loss, policy=policy_loss, alpha=alpha_loss,
                log_prob=log_prob, min_q_new=min_q_new)


def set_grads(nets, log_alpha, l):
    """Each network's gradient of its own loss only (the policy's through Q, not into Q)."""
    log_alpha.grad = None
    for k in ("policy", "v", "q1", "q2"):
        for p, g in zip(flat(nets[k]), torch.autograd.grad(l[k], flat(nets[k]), retain_graph=True)):
            p.grad = g
    l["alpha"].backward()


def case(name, init, steps, alpha_mode, alpha0, target_entropy, n_updates):
    nets = {k: params(v) for k, v in init.items()}
    log_alpha = torch.tensor(math.log(alpha0), dtype=torch.float64, requires_grad=True)
    # One Adam per network (and for log_alpha), kept across the updates as the agent keeps its.
    opts = {k: torch.optim.Adam(flat(nets[k]), lr=LR, eps=ADAM_EPS)
            for k in ("policy", "q1", "q2", "v")}
    alpha_opt = torch.optim.Adam([log_alpha], lr=LR, eps=ADAM_EPS)
    result = dict(name=name, alpha_mode=alpha_mode, alpha_initial=alpha0,
                  target_entropy=target_entropy, updates=[])
    for t in range(n_updates):
        l = losses(nets, log_alpha, steps[t], target_entropy)
        set_grads(nets, log_alpha, l)
        log_prob = l["log_prob"].detach()
        stats = dict(
            v_loss=l["v"].item(), q1_loss=l["q1"].item(), q2_loss=l["q2"].item(),
            policy_loss=l["policy"].item(), mean_q=l["min_q_new"].detach().mean().item(),
            entropy=-log_prob.mean().item(),
            alpha_loss=l["alpha"].item() if alpha_mode == "tuned" else 0.0,
            alpha=log_alpha.detach().exp().item(),
        )
        if t == 0:
            # The losses, log pi and gradients at the start, for the loss/gradient test.
            result.update({k: r(stats[k]) for k in
                           ("v_loss", "q1_loss", "q2_loss", "policy_loss", "alpha_loss")})
            result.update(log_prob=r(log_prob.reshape(-1).tolist()),
                          alpha_grad=r(log_alpha.grad.item()),
                          grads={k: grads_json(nets[k]) for k in ("policy", "q1", "q2", "v")})

        # The update: Adam per network (and log_alpha when tuned), then Polyak on Vbar.
        with torch.no_grad():
            for opt in opts.values():
                opt.step()
            if alpha_mode == "tuned":
                alpha_opt.step()
            for (wt, bt), (wv, bv) in zip(nets["v_target"], nets["v"]):
                wt.mul_(1 - TAU).add_(TAU * wv)
                bt.mul_(1 - TAU).add_(TAU * bv)
        after = dict(
            stats={k: r(v) for k, v in stats.items()},
            nets={k: as_json(nets[k]) for k in nets},
            adam={k: moments_json(opts[k], nets[k]) for k in opts},
            log_alpha=r(log_alpha.item()),
        )
        if alpha_mode == "tuned":
            a = alpha_opt.state[log_alpha]
            after["alpha_adam"] = dict(m=r(a["exp_avg"].item()), v=r(a["exp_avg_sq"].item()))
        result["updates"].append(after)
    return result


def main():
    rng = np.random.default_rng(20211118)
    init = dict(
        policy=make_mlp(rng, OBS, PI_LAYERS, 2 * ACT, out_scale=4.0),  # saturating tanh, clamped stds
        q1=make_mlp(rng, OBS + ACT, QV_LAYERS, 1),
        q2=make_mlp(rng, OBS + ACT, QV_LAYERS, 1),
        v=make_mlp(rng, OBS, QV_LAYERS, 1),
        v_target=make_mlp(rng, OBS, QV_LAYERS, 1),  # differs from V so that Polyak is visible
    )
    f32 = lambda x: np.asarray(x, dtype=np.float32).reshape(-1).tolist()

    def step(terminated, truncated):
        """One update's batch and noise, drawn in this order."""
        batch = dict(
            len=BATCH,
            obs=f32(rng.normal(size=(BATCH, OBS))),
            actions=f32(rng.uniform(-1, 1, size=(BATCH, ACT))),
            rewards=f32(rng.normal(size=BATCH)),
            next_obs=f32(rng.normal(size=(BATCH, OBS))),
            terminated=terminated,
            truncated=truncated,
        )
        return dict(batch=batch, eps=f32(rng.normal(size=(BATCH, ACT))))

    steps = [
        # rows 1, 4 terminated; rows 2, 5 truncated (which must still bootstrap)
        step([0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0]),
        step([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
        step([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ]
    assert len(steps) >= UPDATES
    init_t = {k: [(torch.tensor(w, dtype=torch.float64), torch.tensor(b, dtype=torch.float64))
                  for w, b in v] for k, v in init.items()}
    fixture = dict(
        generator="tests/reference/sac_reference.py (PyTorch %s, float64)" % torch.__version__,
        config=dict(obs_dim=OBS, action_dim=ACT, width=WIDTH, policy_layers=PI_LAYERS,
                    qv_layers=QV_LAYERS, leaky_relu_slope=SLOPE, log_std_min=LOG_STD_MIN,
                    log_std_max=LOG_STD_MAX, gamma=GAMMA, tau=TAU, lr=LR, adam_epsilon=ADAM_EPS),
        weights={k: as_json(v, exact=True) for k, v in init_t.items()},
        steps=steps,
        cases=[
            case("fixed_alpha", init, steps, "fixed", 0.2, -float(ACT), 1),
            case("tuned_alpha", init, steps, "tuned", 0.5, -float(ACT), UPDATES),
        ],
    )
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "sac_v1_fixture.json")
    with open(path + ".tmp", "w") as f:
        json.dump(fixture, f, separators=(",", ":"))
    os.replace(path + ".tmp", path)
    print("wrote", path)


if __name__ == "__main__":
    main()
