#!/usr/bin/env python3
"""Flight by flight: is every thrown ball followed through its flight by one track?

Usage: python3 scripts/stereo_flights.py DIR/truth_1khz.csv TRACKS.csv

A flight is a run of truth rows with in_flight = 1 for one ball (0.15 s or
longer). An instant counts as tracked when some output track is within
50 mm of the truth at that millisecond. A flight passes when at least 95 %
of its instants are tracked, all by the same track id (no identity swap).
"""
import csv, sys, math, collections
truth=sys.argv[1]; tracks=sys.argv[2]
tr=collections.defaultdict(list)
for r in csv.DictReader(open(tracks)):
    tr[round(float(r['t_s'])*1000)].append((int(r['ball_id']),float(r['x_m']),float(r['y_m']),float(r['z_m'])))
flights=[]; cur={}
for r in csv.DictReader(open(truth)):
    b=int(r['ball_id']); f=r['in_flight']=='1'; t=float(r['t_s'])
    if f:
        if b not in cur: cur[b]=[]
        cur[b].append((t,float(r['x_m']),float(r['y_m']),float(r['z_m'])))
    elif b in cur:
        flights.append((b,cur.pop(b)))
for b,v in cur.items(): flights.append((b,v))
flights.sort(key=lambda f:f[1][0][0])
bad=0
for b,v in flights:
    if v[-1][0]-v[0][0] < 0.15: continue
    n=0; ok=0; ids=collections.Counter(); maxe=0
    for (t,x,y,z) in v:
        k=round(t*1000); n+=1
        best=None
        for (i,tx,ty,tz) in tr.get(k,[]):
            e=math.dist((x,y,z),(tx,ty,tz))
            if best is None or e<best[0]: best=(e,i)
        if best and best[0]<0.05: ok+=1; ids[best[1]]+=1; maxe=max(maxe,best[0])
    flag='' if ok/n>0.95 and len(ids)==1 else '  <--'
    if flag: bad+=1
    print('ball %d flight %.2f-%.2f s: %4d ms, tracked %5.1f %%, track ids %s, max err %.1f mm%s'%(b,v[0][0],v[-1][0],n,100*ok/n,dict(ids),maxe*1000,flag))
print('flights:',sum(1 for b,v in flights if v[-1][0]-v[0][0]>=0.15),'not fully tracked by one track:',bad)
