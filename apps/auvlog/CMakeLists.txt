# auvlog
