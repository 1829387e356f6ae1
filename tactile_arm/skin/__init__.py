"""Kinotex-like taxel skin (paper 000, Sec. 2): intensity images and contact regions."""
