// A perceptual colour map (viridis-like, 256 entries) for the waterfall.
const STOPS = [
  [0.0, [13, 8, 35]], [0.15, [50, 20, 95]], [0.3, [63, 64, 150]], [0.45, [38, 120, 142]],
  [0.6, [33, 166, 120]], [0.75, [110, 205, 80]], [0.9, [220, 225, 40]], [1.0, [253, 240, 190]],
];
export const LUT = new Uint8ClampedArray(256 * 4);
for (let i = 0; i < 256; i++) {
  const t = i / 255;
  let k = 0;
  while (k < STOPS.length - 2 && t > STOPS[k + 1][0]) k++;
  const [t0, c0] = STOPS[k], [t1, c1] = STOPS[k + 1];
  const u = (t - t0) / (t1 - t0);
  for (let j = 0; j < 3; j++) LUT[i * 4 + j] = c0[j] + (c1[j] - c0[j]) * u;
  LUT[i * 4 + 3] = 255;
}
