#!/usr/bin/env python3
"""Writes catheter.obj: a thin tube (radius 1.5 voxels, 8 sides) along the longest vessel of
../shared/data/aneurism/aneurism.vti, in voxel coordinates (scene: frame: voxel).

The path: the voxels above 80 (the vessels of the regression scene's transfer function), the
largest 26-connected component, the two ends of its longest breadth-first path (farthest
voxel from any voxel, then farthest from that), the path between them, smoothed with a
moving average of 9 voxels and kept every 3rd point. Needs numpy and vtk (build/vtkvenv).

Usage: make_catheter.py VTI OUT.obj
"""
import sys
from collections import deque

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy


def load(path):
    r = vtk.vtkXMLImageDataReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    nx, ny, nz = img.GetDimensions()
    return vtk_to_numpy(img.GetPointData().GetScalars()).reshape(nz, ny, nx)  # z, y, x


OFFSETS = [(dz, dy, dx) for dz in (-1, 0, 1) for dy in (-1, 0, 1) for dx in (-1, 0, 1)
           if (dz, dy, dx) != (0, 0, 0)]


def bfs(mask, start):
    """Breadth-first distances and parents over the 26-connected voxels of mask."""
    parent = {start: None}
    order = [start]
    q = deque([start])
    while q:
        v = q.popleft()
        for d in OFFSETS:
            w = (v[0] + d[0], v[1] + d[1], v[2] + d[2])
            if w in parent or not (0 <= w[0] < mask.shape[0] and 0 <= w[1] < mask.shape[1]
                                   and 0 <= w[2] < mask.shape[2]) or not mask[w]:
                continue
            parent[w] = v
            order.append(w)
            q.append(w)
    return parent, order


def main():
    vol = load(sys.argv[1])
    mask = vol > 80
    seen = np.zeros_like(mask)
    best = []
    for v in map(tuple, np.argwhere(mask)):
        if seen[v]:
            continue
        _, comp = bfs(mask, v)
        for c in comp:
            seen[c] = True
        if len(comp) > len(best):
            best = comp
    _, order = bfs(mask, best[0])
    a = order[-1]
    parent, order = bfs(mask, a)
    b = order[-1]
    path = []
    while b is not None:
        path.append(b)
        b = parent[b]
    p = np.array(path, dtype=float)[:, ::-1]  # x, y, z
    k = 9
    smooth = np.array([p[max(0, i - k // 2):i + k // 2 + 1].mean(axis=0) for i in range(len(p))])
    pts = smooth[::3]
    radius, sides = 1.5, 8
    verts, faces = [], []
    for i, c in enumerate(pts):
        t = pts[min(i + 1, len(pts) - 1)] - pts[max(i - 1, 0)]
        t /= np.linalg.norm(t)
        u = np.cross(t, [0.0, 0.0, 1.0] if abs(t[2]) < 0.9 else [1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        w = np.cross(t, u)
        for s in range(sides):
            ang = 2 * np.pi * s / sides
            verts.append(c + radius * (np.cos(ang) * u + np.sin(ang) * w))
    for i in range(len(pts) - 1):
        for s in range(sides):
            a0, a1 = i * sides + s, i * sides + (s + 1) % sides
            b0, b1 = a0 + sides, a1 + sides
            faces.append((a0, a1, b1, b0))
    for end, base in ((0, 0), (1, (len(pts) - 1) * sides)):  # end caps
        ring = [base + s for s in range(sides)]
        faces.append(tuple(ring if end else ring[::-1]))
    with open(sys.argv[2], "w") as f:
        f.write(f"# catheter along the longest vessel of aneurism.vti ({len(path)} voxels), "
                f"voxel coordinates; made by make_catheter.py\n")
        for v in verts:
            f.write("v {:.3f} {:.3f} {:.3f}\n".format(*v))
        for face in faces:
            f.write("f " + " ".join(str(i + 1) for i in face) + "\n")
    print(f"{len(path)} path voxels, {len(pts)} rings, {len(verts)} vertices, {len(faces)} faces")


if __name__ == "__main__":
    main()
