"""How fast can the paper's network learn to aim? An imitation study.

    .venv/bin/python bench/bench_imitation.py

5,000 random layouts (1-15 reds) with the expert's shot as the target, one
sample per back-propagation step (the paper's online rule), then the median
aiming error against the expert on 500 held-out layouts. Compares the
paper's sigmoid hidden layers with tanh hidden layers (output a sigmoid in
both) and two optimisers. Figures are quoted in docs/players.md.
"""
import numpy as np, torch, math, time, sys
from cuelearn.game.layout import random_layout
from cuelearn.agents.expert import Expert
from cuelearn.encodings import ObservationEncoding, balls_from_state
from cuelearn.physics import get_table
torch.set_num_threads(1)
T = get_table(); enc = ObservationEncoding("tuples"); ex = Expert()
def data(n, seed):
    X=[];Y=[]
    for k in range(n):
        lay = random_layout(seed+k, n_reds=np.random.default_rng(seed+k).integers(1,16))
        st = lay.to_state()
        X.append(enc.encode(st)); Y.append(ex.action(balls_from_state(st, T), "vector"))
    return np.array(X, np.float32), np.array(Y, np.float32)
Xtr,Ytr = data(5000, 0); Xte,Yte = data(500, 10**6)
def ang(y): return np.arctan2(2*y[:,2]-1, 2*y[:,1]-1)
def run(act, opt, lr, hidden=(150,100,20), epochs=1):
    torch.manual_seed(0)
    layers=[]; sizes=(75,*hidden,3)
    for a,b in zip(sizes[:-1], sizes[1:]): layers.append(torch.nn.Linear(a,b))
    params=[p for l in layers for p in l.parameters()]
    o = torch.optim.Adam(params, lr=lr) if opt=='adam' else torch.optim.SGD(params, lr=lr, momentum=0.6)
    f = {'tanh': torch.tanh, 'sigmoid': torch.sigmoid, 'relu': torch.relu}[act]
    def fwd(x):
        x = 2*x-1
        for l in layers[:-1]: x = f(l(x))
        return torch.sigmoid(layers[-1](x))
    X=torch.from_numpy(Xtr); Y=torch.from_numpy(Ytr)
    t0=time.time()
    for e in range(epochs):
        for i in range(len(X)):
            o.zero_grad(); loss=0.5*((fwd(X[i:i+1])-Y[i:i+1])**2).sum(); loss.backward(); o.step()
    with torch.no_grad(): p=fwd(torch.from_numpy(Xte)).numpy()
    err=np.degrees(np.abs((ang(p)-ang(Yte)+np.pi)%(2*np.pi)-np.pi))
    print(act,opt,lr,hidden,'median err %.1f deg, <15deg: %.2f, power err %.3f, %.1fs'%(np.median(err), np.mean(err<15), np.mean(abs(p[:,0]-Yte[:,0])), time.time()-t0), flush=True)






if __name__ == "__main__":
    run('sigmoid', 'sgd', 0.2)   # the paper's network and rule
    run('tanh', 'sgd', 0.05)     # tanh hidden layers, same rule
    run('tanh', 'adam', 3e-4)
    run('relu', 'adam', 1e-3)
