# module geo
