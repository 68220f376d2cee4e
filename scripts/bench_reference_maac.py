"""Times one MAAC update in PyTorch, structured like the reference code
(Iqbal & Sha's MAAC: per-agent nn.Sequential encoders with a non-affine
BatchNorm on their inputs, one ModuleList of key/query/value extractors per
head, SAC losses, 1/N shared-gradient scaling, clip_grad_norm, soft target
updates), at the shapes `trainer bench update` uses.

It is the baseline `scripts/bench-update` compares `trainer bench update`
with; it prints one JSON object. Needs `torch` (CPU is enough).
"""

import argparse
import json
import statistics
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


class Policy(nn.Module):
    """obs -> 128 -> 128 -> 7, leaky ReLU, BatchNorm on the input."""

    def __init__(self, obs_dim, actions, hidden):
        super().__init__()
        self.norm = nn.BatchNorm1d(obs_dim, affine=False)
        self.fc1 = nn.Linear(obs_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.fc3 = nn.Linear(hidden, actions)

    def forward(self, obs):
        h = F.leaky_relu(self.fc1(self.norm(obs)))
        logits = self.fc3(F.leaky_relu(self.fc2(h)))
        probs = F.softmax(logits, dim=1)
        idx = torch.multinomial(probs, 1)
        act = torch.zeros_like(probs).scatter_(1, idx, 1.0)
        log_probs = F.log_softmax(logits, dim=1)
        return act, probs, log_probs, (log_probs * act).sum(1, keepdim=True), logits


class AttentionCritic(nn.Module):
    def __init__(self, agents, obs_dim, actions, hidden, heads):
        super().__init__()
        self.n, self.heads = agents, heads
        d = hidden // heads
        self.critic_encoders = nn.ModuleList()
        self.state_encoders = nn.ModuleList()
        self.critics = nn.ModuleList()
        for _ in range(agents):
            enc = nn.Sequential(nn.BatchNorm1d(obs_dim + actions, affine=False), nn.Linear(obs_dim + actions, hidden), nn.LeakyReLU())
            self.critic_encoders.append(enc)
            senc = nn.Sequential(nn.BatchNorm1d(obs_dim, affine=False), nn.Linear(obs_dim, hidden), nn.LeakyReLU())
            self.state_encoders.append(senc)
            self.critics.append(nn.Sequential(nn.Linear(2 * hidden, hidden), nn.LeakyReLU(), nn.Linear(hidden, actions)))
        self.keys = nn.ModuleList([nn.Linear(hidden, d, bias=False) for _ in range(heads)])
        self.selectors = nn.ModuleList([nn.Linear(hidden, d, bias=False) for _ in range(heads)])
        self.values = nn.ModuleList([nn.Sequential(nn.Linear(hidden, d), nn.LeakyReLU()) for _ in range(heads)])
        self.shared = [self.keys, self.selectors, self.values, self.critic_encoders]

    def scale_shared_grads(self):
        for module in self.shared:
            for p in module.parameters():
                p.grad.data.mul_(1.0 / self.n)

    def forward(self, obs, acts, regularize=False):
        sa = [enc(torch.cat((o, a), 1)) for enc, o, a in zip(self.critic_encoders, obs, acts)]
        s = [enc(o) for enc, o in zip(self.state_encoders, obs)]
        keys = [[k(e) for e in sa] for k in self.keys]
        values = [[v(e) for e in sa] for v in self.values]
        sels = [[q(e) for e in s] for q in self.selectors]
        other = [[] for _ in range(self.n)]
        logits_all = [[] for _ in range(self.n)]
        for hk, hv, hs in zip(keys, values, sels):
            for i, sel in enumerate(hs):
                ks = [k for j, k in enumerate(hk) if j != i]
                vs = [v for j, v in enumerate(hv) if j != i]
                logits = torch.matmul(sel.view(sel.shape[0], 1, -1), torch.stack(ks).permute(1, 2, 0))
                scaled = logits / (ks[0].shape[1] ** 0.5)
                w = F.softmax(scaled, dim=2)
                other[i].append((torch.stack(vs).permute(1, 2, 0) * w).sum(dim=2))
                logits_all[i].append(logits)
        out = []
        for i in range(self.n):
            q_all = self.critics[i](torch.cat((s[i], *other[i]), dim=1))
            q = q_all.gather(1, acts[i].max(dim=1, keepdim=True)[1])
            regs = 1e-3 * sum((l ** 2).mean() for l in logits_all[i]) if regularize else None
            out.append((q, q_all, regs))
        return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--agents", type=int, default=5)
    ap.add_argument("--obs-dim", type=int, default=84)
    ap.add_argument("--batch", type=int, default=1024)
    ap.add_argument("--updates", type=int, default=20)
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0: torch's default)")
    ap.add_argument("--flush-denormal", action="store_true", help="torch.set_flush_denormal(True), as our trainer does")
    args = ap.parse_args()
    if args.flush_denormal:
        torch.set_flush_denormal(True)
    if args.threads:
        torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    n, dim, acts, b = args.agents, args.obs_dim, 7, args.batch
    gamma, tau, reward_scale = 0.99, 0.001, 100.0
    pols = [Policy(dim, acts, 128) for _ in range(n)]
    tpols = [Policy(dim, acts, 128) for _ in range(n)]
    critic, tcritic = AttentionCritic(n, dim, acts, 128, 4), AttentionCritic(n, dim, acts, 128, 4)
    tcritic.load_state_dict(critic.state_dict())
    for p, t in zip(pols, tpols):
        t.load_state_dict(p.state_dict())
    copt = torch.optim.Adam(critic.parameters(), lr=1e-3, weight_decay=1e-3)
    popts = [torch.optim.Adam(p.parameters(), lr=1e-3) for p in pols]

    def batch():
        obs = [torch.randn(b, dim) for _ in range(n)]
        a = [F.one_hot(torch.randint(0, acts, (b,)), acts).float() for _ in range(n)]
        r = [torch.randn(b) for _ in range(n)]
        nobs = [torch.randn(b, dim) for _ in range(n)]
        d = [torch.zeros(b) for _ in range(n)]
        return obs, a, r, nobs, d

    def update(obs, a, r, nobs, d):
        # Critic.
        with torch.no_grad():
            nxt = [p(o) for p, o in zip(tpols, nobs)]
            nq = tcritic(nobs, [x[0] for x in nxt])
        rets = critic(obs, a, regularize=True)
        loss = 0
        for i in range(n):
            y = r[i].view(-1, 1) + gamma * nq[i][0] * (1 - d[i].view(-1, 1)) - nxt[i][3] / reward_scale
            loss = loss + F.mse_loss(rets[i][0], y.detach()) + rets[i][2]
        copt.zero_grad()
        loss.backward()
        critic.scale_shared_grads()
        nn.utils.clip_grad_norm_(critic.parameters(), 10 * n)
        copt.step()
        # Policies.
        samples = [p(o) for p, o in zip(pols, obs)]
        for prm in critic.parameters():
            prm.requires_grad = False
        rets = critic(obs, [s[0] for s in samples])
        for i, (pol, opt) in enumerate(zip(pols, popts)):
            _, probs, _, log_pi, logits = samples[i]
            q, q_all, _ = rets[i]
            v = (q_all * probs).sum(dim=1, keepdim=True)
            target = q - v
            ploss = (log_pi * (log_pi / reward_scale - target).detach()).mean() + 1e-3 * (logits ** 2).mean()
            opt.zero_grad()
            ploss.backward(retain_graph=True)
            nn.utils.clip_grad_norm_(pol.parameters(), 0.5)
            opt.step()
        for prm in critic.parameters():
            prm.requires_grad = True
        # Targets.
        with torch.no_grad():
            for t, s in [(tcritic, critic)] + list(zip(tpols, pols)):
                for tp, sp in zip(t.parameters(), s.parameters()):
                    tp.mul_(1 - tau).add_(sp, alpha=tau)

    times = []
    for k in range(args.updates + 2):
        data = batch()
        start = time.perf_counter()
        update(*data)
        if k >= 2:
            times.append((time.perf_counter() - start) * 1e3)
    print(json.dumps({
        "impl": "pytorch-reference-structure",
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "flush_denormal": args.flush_denormal,
        "agents": n,
        "obs_dim": dim,
        "batch": b,
        "updates": args.updates,
        "ms_per_update": statistics.median(times),
        "min_ms": min(times),
        "max_ms": max(times),
    }))


if __name__ == "__main__":
    main()
